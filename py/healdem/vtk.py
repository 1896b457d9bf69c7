"""VTK snapshots for ParaView, written by healdem itself (VTK XML PolyData, numpy only, no YADE,
no vtk package).

    rec = healdem.vtk.VtkRecorder("out/vtk", every=5000)   # every 5000 steps
    rec.start(scene)                                        # snapshot 0: the initial state
    scene.run(200000, until=lambda: rec(scene), check_every=1000)
    rec.snapshot(scene)                                     # and the final state

``rec(scene)`` writes a snapshot when at least ``every`` steps have passed since the last one
(the first call writes one if none was written yet) and returns False, so it serves as, or
inside, a run's ``until`` callback (which a run calls every ``check_every`` steps, never at the
initial state: that is what ``start`` is for). ``rec.snapshot(scene)`` writes one now.

Files in the folder, for snapshot k = 0, 1, 2, ... (k with five digits: ``particles_00000.vtp``):

    particles_<k>.vtp   the spheres
    contacts_<k>.vtp    the touching particle-particle contacts (not with contacts=False)
    walls_<k>.vtp       the six walls as the faces of the box (scenes with walls only)
    series.pvd          the ParaView collection of all of them with the simulated time [µs]

``series.pvd`` is rewritten after every snapshot, so ParaView opens the whole series from it
(File > Open series.pvd); every file is written atomically (temporary file, then rename).

**Resumable.** A recorder made on a folder that already holds ``series.pvd`` continues that
series: its snapshots are kept, the next one gets the next number. At its first snapshot
(or call) it drops the snapshots recorded after the scene's current time (those of a run that
was cut short and is being resumed from an earlier state: they are written again), and a
snapshot at the current step replaces the one recorded there instead of adding a second.
``resume=False`` starts a new series in the folder.

Format: VTK XML PolyData, version 1.0, ``byte_order="LittleEndian"``, ``header_type="UInt64"``,
every array ``format="binary"``: base64 of one block, a UInt64 byte count followed by the
little-endian values (Float64, Int32 or Int64), as VTK's own writer encodes uncompressed inline
data. Each file's FieldData holds ``TimeValue`` [µs] (ParaView's time of the file) and ``step``.
:func:`read_vtp` reads these files (and the ASCII ones of earlier healdem versions).

Particles (points at the centres, one vertex cell each), point data: ``radius`` [mm],
``velocity`` (3) [mm/µs] (the leapfrog half step), ``kc`` [mg/µs²], ``healed`` (0/1),
``material`` (index). In ParaView: Glyph filter, sphere glyph, scale by ``radius``, scale
factor 2... or Point Gaussian with ``radius``.

Contacts (one line per touching particle-particle pair; across a periodic boundary from i to
j's nearest image), cell data from ``Scene.contact_forces()`` (the law at the state of the
snapshot): ``delta`` [mm], ``delta_max`` [mm], ``fn`` [1e3 N] (the normal force on i, with its
dashpot), ``ft`` (3) [1e3 N], ``law_branch`` (1 loading, 2 un/reloading, 3 limit, 4 adhesive),
``e_normal``, ``e_tangential`` [mg mm²/µs²] (the stored energies), ``healed_partners`` (0, 1
or 2). Wall contacts are not drawn (their forces are in ``Scene.contact_forces()``, j < 0).

Walls (8 points, the box corners from the walls' current positions; one quad per wall, in the
order of ``scene.walls``: x-, x+, y-, y+, z-, z+), cell data: ``wall`` (0..5, that order),
``axis`` (0, 1, 2), ``side`` (-1, +1), ``position`` [mm], ``stress`` [1e9 Pa] (compressive
positive), ``load`` [1e3 N], ``contacts``. A periodic scene has no walls file.

Units: mm, mg, µs.
"""
from __future__ import annotations

import base64
import pathlib
import re
import struct
import xml.sax.saxutils

import numpy as np

from .io import atomic_path

__all__ = ["write_particles", "write_contacts", "write_walls", "contact_table", "wall_table", "write_pvd",
           "read_pvd", "VtkRecorder", "read_vtp"]

_DTYPES = {"Float64": "<f8", "Float32": "<f4", "Int32": "<i4", "Int64": "<i8", "UInt8": "<u1", "UInt32": "<u4",
           "UInt64": "<u8", "Int8": "<i1", "Int16": "<i2", "UInt16": "<u2"}
KINDS = ("particles", "contacts", "walls")


def _encode(values, kind: str) -> str:
    """base64 of [UInt64 byte count][little-endian values]: one block, as VTK writes inline binary."""
    raw = np.ascontiguousarray(np.asarray(values).ravel(), dtype=_DTYPES[kind]).tobytes()
    return base64.b64encode(struct.pack("<Q", len(raw)) + raw).decode("ascii")


def _array(name, values, kind=None, tuples=False):
    values = np.asarray(values)
    if kind is None:
        kind = "Int32" if values.dtype.kind in "iub" else "Float64"
    ncomp = values.shape[1] if values.ndim == 2 else 1
    extra = f' NumberOfTuples="{len(values)}"' if tuples else ""
    return (f'<DataArray type="{kind}" Name="{xml.sax.saxutils.escape(name)}" NumberOfComponents="{ncomp}"{extra} '
            f'format="binary">{_encode(values, kind)}</DataArray>')


def _vtp(path, points, scene, point_data=None, verts=False, lines=None, polys=None, cell_data=None):
    """PolyData file ``path``: ``points`` (n, 3); one vertex cell per point if ``verts``, else
    ``lines`` (m, 2) or ``polys`` (m, 4) as point indices; FieldData TimeValue and step of ``scene``."""
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    n_verts = len(points) if verts else 0
    lines = None if lines is None else np.asarray(lines, dtype=np.int64).reshape(-1, 2)
    polys = None if polys is None else np.asarray(polys, dtype=np.int64).reshape(-1, 4)
    parts = ['<?xml version="1.0"?>',
             '<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" header_type="UInt64">', "<PolyData>",
             "<FieldData>", _array("TimeValue", [float(scene.time)], "Float64", tuples=True),
             _array("step", [int(scene.step)], "Int64", tuples=True), "</FieldData>",
             f'<Piece NumberOfPoints="{len(points)}" NumberOfVerts="{n_verts}" '
             f'NumberOfLines="{0 if lines is None else len(lines)}" NumberOfStrips="0" '
             f'NumberOfPolys="{0 if polys is None else len(polys)}">',
             "<Points>", _array("Points", points, "Float64"), "</Points>", "<PointData>"]
    for name, v in (point_data or {}).items():
        parts.append(_array(name, v))
    parts.append("</PointData><CellData>")
    for name, v in (cell_data or {}).items():
        parts.append(_array(name, v))
    parts.append("</CellData>")
    for tag, cells in (("Verts", np.arange(n_verts).reshape(-1, 1) if verts else None), ("Lines", lines),
                       ("Polys", polys)):
        if cells is not None:
            m, size = cells.shape
            parts += [f"<{tag}>", _array("connectivity", cells.ravel(), "Int64"),
                      _array("offsets", size * np.arange(1, m + 1), "Int64"), f"</{tag}>"]
    parts += ["</Piece>", "</PolyData>", "</VTKFile>", ""]
    with atomic_path(path) as tmp:
        tmp.write_text("\n".join(parts))
    return pathlib.Path(path)


def write_particles(scene, path):
    """particles .vtp of ``scene`` at ``path`` (see the module doc for the arrays)."""
    return _vtp(path, np.asarray(scene.pos), scene, {
        "radius": np.asarray(scene.radius), "velocity": np.asarray(scene.vel), "kc": np.asarray(scene.kc),
        "healed": np.asarray(scene.healed).astype(np.int32), "material": np.asarray(scene.material).astype(np.int32)},
        verts=True)


def contact_table(scene) -> dict:
    """The touching particle-particle contacts as numpy arrays (Scene.contact_forces without the
    wall contacts): i, j, branch (M,3) = r_i - r_j (nearest image) [mm], delta, delta_max [mm],
    fn [1e3 N], ft (M,3) [1e3 N], law_branch (1 loading, 2 un/reloading, 3 limit, 4 adhesive),
    e_normal, e_tangential [mg mm²/µs²], healed_partners."""
    t = scene.contact_forces()
    pair = t["j"] >= 0
    t = {k: v[pair] for k, v in t.items()}
    i, j = t["i"].astype(np.int64), t["j"].astype(np.int64)
    a = np.asarray(scene.radius)
    return {"i": i, "j": j, "branch": t["normal"] * (a[i] + a[j] - t["delta"])[:, None], "delta": t["delta"],
            "delta_max": t["delta_max"], "fn": t["fn"], "ft": t["ft"], "law_branch": t["branch"],
            "e_normal": t["e_normal"], "e_tangential": t["e_tangential"],
            "healed_partners": t["healed"]}


def write_contacts(scene, path):
    """contacts .vtp of ``scene`` at ``path``: one line from centre i to centre j (its nearest image)."""
    c = contact_table(scene)
    pos = np.asarray(scene.pos)
    m = len(c["i"])
    points = np.empty((2 * m, 3))
    points[0::2] = pos[c["i"]]
    points[1::2] = pos[c["i"]] - c["branch"]
    return _vtp(path, points, scene, lines=np.arange(2 * m).reshape(m, 2),
                cell_data={k: c[k] for k in ("delta", "delta_max", "fn", "ft", "law_branch", "e_normal", "e_tangential",
                                             "healed_partners")})


def wall_table(scene) -> dict:
    """The box of ``scene``'s walls: ``corners`` (8, 3) [mm] (corner b has, along axis a, the
    x+/y+/z+ wall's position if bit a of b is set, else the x-/y-/z- one's), ``quads`` (6, 4)
    corner indices of each wall's face (scene.walls order), and per wall: wall (index), axis,
    side, position [mm], stress [1e9 Pa], load [1e3 N], contacts. Empty without walls."""
    walls = list(scene.walls)
    if not walls:
        return {"corners": np.zeros((0, 3)), "quads": np.zeros((0, 4), dtype=np.int64), "wall": np.zeros(0, np.int32)}
    lo, hi = np.zeros(3), np.zeros(3)
    for w in walls:
        (hi if w.side > 0 else lo)[w.axis] = w.position
    bits = np.array([[(b >> a) & 1 for a in range(3)] for b in range(8)])
    corners = np.where(bits == 1, hi, lo)
    quads = []
    for w in walls:
        u, v = [a for a in range(3) if a != w.axis]
        fixed = (1 << w.axis) if w.side > 0 else 0
        quads.append([fixed | (bu << u) | (bv << v) for bu, bv in ((0, 0), (1, 0), (1, 1), (0, 1))])
    return {"corners": corners, "quads": np.array(quads, dtype=np.int64),
            "wall": np.arange(len(walls), dtype=np.int32), "axis": np.array([w.axis for w in walls], dtype=np.int32),
            "side": np.array([w.side for w in walls], dtype=np.int32),
            "position": np.array([w.position for w in walls], dtype=float),
            "stress": np.array([w.stress for w in walls], dtype=float),
            "load": np.array([w.load for w in walls], dtype=float),
            "contacts": np.array([w.contacts for w in walls], dtype=np.int32)}


def write_walls(scene, path):
    """walls .vtp of ``scene`` at ``path``: the box, one quad per wall (module doc); a scene
    without walls is refused."""
    t = wall_table(scene)
    if not len(t["wall"]):
        raise ValueError("the scene has no walls (a periodic cell or none): no walls file to write")
    return _vtp(path, t["corners"], scene, polys=t["quads"],
                cell_data={k: t[k] for k in ("wall", "axis", "side", "position", "stress", "load", "contacts")})


def write_pvd(path, entries):
    """ParaView collection ``path`` of ``entries``: (time [µs], part, file relative to path)."""
    rows = "\n".join(f'<DataSet timestep="{t!r}" group="" part="{part}" file="{xml.sax.saxutils.escape(str(f))}"/>'
                     for t, part, f in ((float(t), int(p), f) for t, p, f in entries))
    with atomic_path(path) as tmp:
        tmp.write_text('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
                       f"<Collection>\n{rows}\n</Collection>\n</VTKFile>\n")
    return pathlib.Path(path)


def read_pvd(path) -> list:
    """The entries (time [µs], part, file) of a ParaView collection written by :func:`write_pvd`."""
    import xml.etree.ElementTree as ET

    return [(float(d.get("timestep")), int(d.get("part", 0)), d.get("file"))
            for d in ET.parse(path).getroot().iter("DataSet")]


_NAME = re.compile(r"^(particles|contacts|walls)_(\d+)\.vtp$")


class VtkRecorder:
    """Snapshots of a scene into folder ``out`` (the module doc has the files and their names):
    ``rec(scene)`` writes one when at least ``every`` steps passed since the last (the first
    call writes one if there is none) and returns False, so it serves as, or inside, a run's
    ``until`` callback: ``scene.run(n, until=lambda: rec(scene), check_every=...)``;
    :meth:`snapshot` (or :meth:`start`, for the initial state) writes one now.

    ``contacts=False``: no contacts files; ``walls=False``: no walls files. On a folder that
    holds a ``series.pvd`` the recorder continues that series (``resume=False``: starts anew).

    ``snapshots``: one dict per snapshot, {"k", "time" [µs], "step" (None if unknown),
    "files": {kind: file name}}; ``entries``: the (time, part, file) rows of series.pvd."""

    def __init__(self, out, every: int = 10000, contacts: bool = True, walls: bool = True, resume: bool = True):
        if isinstance(every, bool) or int(every) != every or every < 1:
            raise ValueError(f"every = {every} is invalid: must be an integer >= 1 [steps]")
        self.out, self.every, self.contacts, self.walls = pathlib.Path(out), int(every), bool(contacts), bool(walls)
        self.kinds = ("particles",) + (("contacts",) if self.contacts else ()) + (("walls",) if self.walls else ())
        self.snapshots = []
        self._synced = False  # the resumed series cut to the scene's time (at the first snapshot or call)
        pvd = self.out / "series.pvd"
        if resume and pvd.exists():
            self._load(pvd)

    def _load(self, pvd):
        by_k = {}
        for t, _part, f in read_pvd(pvd):
            m = _NAME.match(pathlib.PurePath(f).name)
            if m is None:
                raise ValueError(f"{pvd}: file {f!r} is not one of a healdem VtkRecorder series "
                                 "(particles_<k>.vtp, contacts_<k>.vtp, walls_<k>.vtp); give another folder")
            snap = by_k.setdefault(int(m.group(2)), {"k": int(m.group(2)), "time": t, "step": None, "files": {}})
            snap["files"][m.group(1)] = f
        self.snapshots = [by_k[k] for k in sorted(by_k)]
        if [s["k"] for s in self.snapshots] != list(range(len(self.snapshots))):
            raise ValueError(f"{pvd}: snapshot numbers {[s['k'] for s in self.snapshots]} are not 0, 1, 2, ...: not a "
                             "series this recorder wrote; give another folder")
        for snap in self.snapshots:
            snap["step"] = self._step_of(snap)

    def _step_of(self, snap):
        """The step in the FieldData of a snapshot's particles file (at its top: the first
        kilobytes are read), None for an older (ASCII) file or a missing one."""
        try:
            with open(self.out / snap["files"]["particles"], "rb") as f:
                head = f.read(4096).decode("ascii", "replace")
            m = re.search(r'<DataArray type="Int64" Name="step"[^>]*format="binary">([^<]*)<', head)
            raw = base64.b64decode(m.group(1))
            return int(struct.unpack("<Qq", raw[:16])[1])
        except (OSError, KeyError, AttributeError, ValueError, struct.error):
            return None  # judged by its time (see _sync)

    @property
    def entries(self) -> list:
        return [(s["time"], self.kinds.index(kind) if kind in self.kinds else len(self.kinds), f)
                for s in self.snapshots for kind, f in sorted(s["files"].items(), key=lambda kv: KINDS.index(kv[0]))]

    @property
    def last_step(self):
        return self.snapshots[-1]["step"] if self.snapshots else None

    def _sync(self, scene):
        """Drop the snapshots after the scene's time (a resumed run writes them again)."""
        if self._synced:
            return
        self._synced = True
        tol = 0.5 * scene.dt if scene.dt > 0 else 0.0
        while self.snapshots and self.snapshots[-1]["time"] > scene.time + tol:
            self.snapshots.pop()
        for snap in self.snapshots:  # an older file without its step: from its time, at the scene's dt
            if snap["step"] is None:
                snap["step"] = int(scene.step - round((scene.time - snap["time"]) / scene.dt)) if scene.dt > 0 else 0

    def __call__(self, scene) -> bool:
        self._sync(scene)
        if self.last_step is None or scene.step - self.last_step >= self.every:
            self.snapshot(scene)
        return False

    def snapshot(self, scene) -> int:
        """Write a snapshot of ``scene`` now (replacing one recorded at this same step) and
        rewrite series.pvd; returns its number k."""
        self._sync(scene)
        if self.snapshots and self.snapshots[-1]["step"] == scene.step:
            self.snapshots.pop()
        k = len(self.snapshots)
        files = {}
        for kind in self.kinds:
            if kind == "walls" and not len(scene.walls):
                continue
            name = f"{kind}_{k:05d}.vtp"
            {"particles": write_particles, "contacts": write_contacts, "walls": write_walls}[kind](scene,
                                                                                                  self.out / name)
            files[kind] = name
        self.snapshots.append({"k": k, "time": float(scene.time), "step": int(scene.step), "files": files})
        write_pvd(self.out / "series.pvd", self.entries)
        return k

    def start(self, scene) -> int:
        """The snapshot of the state the run starts from (before its first step); the same as
        :meth:`snapshot`, named for the call before ``scene.run``."""
        return self.snapshot(scene)


def _decode(da, header: str):
    kind = da.get("type")
    if kind not in _DTYPES:
        raise ValueError(f"DataArray {da.get('Name')!r}: type {kind!r} is not read here")
    if da.get("format", "ascii") == "ascii":
        return np.array((da.text or "").split(), dtype=np.dtype(_DTYPES[kind]).newbyteorder("="))
    if da.get("format") != "binary":
        raise ValueError(f"DataArray {da.get('Name')!r}: format {da.get('format')!r} is not read here")
    raw = base64.b64decode("".join((da.text or "").split()))
    hsize = 8 if header == "UInt64" else 4
    (nbytes,) = struct.unpack("<Q" if hsize == 8 else "<I", raw[:hsize])
    if nbytes != len(raw) - hsize:
        raise ValueError(f"DataArray {da.get('Name')!r}: header says {nbytes} bytes, {len(raw) - hsize} follow")
    return np.frombuffer(raw[hsize:], dtype=_DTYPES[kind]).astype(np.dtype(_DTYPES[kind]).newbyteorder("="))


def read_vtp(path) -> dict:
    """The arrays of a .vtp written here, by name ('Points', FieldData 'TimeValue' and 'step'
    included; 'connectivity' and 'offsets' of the file's cells), as numpy arrays; reads the
    binary files written now and the ASCII ones of earlier versions."""
    import xml.etree.ElementTree as ET

    root = ET.parse(path).getroot()
    if root.get("byte_order", "LittleEndian") != "LittleEndian":
        raise ValueError(f"{path}: byte_order {root.get('byte_order')} is not read here")
    header = root.get("header_type", "UInt32")
    out = {}
    for da in root.iter("DataArray"):
        values = _decode(da, header)
        if values.dtype.kind in "iu":
            values = values.astype(np.int64)
        ncomp = int(da.get("NumberOfComponents", "1"))
        out[da.get("Name")] = values.reshape(-1, ncomp) if ncomp > 1 else values
    return out
