"""VTK snapshots for ParaView, written by healdem itself (plain XML VTK, numpy only, no YADE).

    rec = healdem.vtk.VtkRecorder("out/vtk", every=5000)   # a callable: rec(scene) writes when due
    scene.run(200000, until=lambda: rec(scene) and False, check_every=1000)
    compress(..., vtk=...) is not needed: any run's ``until`` callback can call it.

Each snapshot k writes ``particles_<k>.vtp`` and ``contacts_<k>.vtp``; ``series.pvd`` (rewritten
after every snapshot) lists them with the simulated time, so ParaView opens the whole series
from it. Every file is written atomically (temporary file, then rename).

Particles (points at the centres), point data: ``radius`` [mm], ``velocity`` (3) [mm/µs] (the
leapfrog half step), ``kc`` [mg/µs²], ``healed`` (0/1), ``material`` (index). In ParaView:
Glyph filter, sphere glyph, scale by ``radius``, scale factor 2... or Point Gaussian with
``radius``.

Contacts (one line per touching particle-particle pair; across a periodic boundary from i to
j's nearest image), cell data: ``delta`` [mm] (overlap at the end of the step), ``delta_max``
[mm] (the history δmax), ``fn`` [1e3 N] (the normal force without its dashpot, derived from
δ, δmax and the partners' kc by the law of doc/design/MODEL.md: healdem does not expose its
per-contact forces to Python; it differs from the force of the step by the particles' motion
of one step), ``healed_partners`` (0, 1 or 2). Wall contacts are not listed (not exposed).
Units: mm, mg, µs.
"""
from __future__ import annotations

import pathlib
import xml.sax.saxutils

import numpy as np

from .io import atomic_path

__all__ = ["write_particles", "write_contacts", "contact_table", "write_pvd", "VtkRecorder", "read_vtp"]


def _array(name, values, components=1):
    values = np.asarray(values)
    kind = "Int32" if values.dtype.kind in "iub" else "Float64"
    fmt = "%d" if kind == "Int32" else "%.10g"
    text = " ".join(fmt % v for v in values.ravel())
    return (f'<DataArray type="{kind}" Name="{xml.sax.saxutils.escape(name)}" NumberOfComponents="{components}" '
            f'format="ascii">{text}</DataArray>')


def _vtp(path, points, point_data=None, lines=None, cell_data=None):
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    n_lines = 0 if lines is None else len(lines)
    parts = ['<?xml version="1.0"?>', '<VTKFile type="PolyData" version="0.1" byte_order="LittleEndian">',
             "<PolyData>", f'<Piece NumberOfPoints="{len(points)}" NumberOfVerts="{0 if lines is not None else len(points)}" '
             f'NumberOfLines="{n_lines}" NumberOfStrips="0" NumberOfPolys="0">', "<Points>",
             _array("Points", points, 3), "</Points>"]
    parts.append("<PointData>")
    for name, v in (point_data or {}).items():
        v = np.asarray(v)
        parts.append(_array(name, v, v.shape[1] if v.ndim == 2 else 1))
    parts.append("</PointData><CellData>")
    for name, v in (cell_data or {}).items():
        v = np.asarray(v)
        parts.append(_array(name, v, v.shape[1] if v.ndim == 2 else 1))
    parts.append("</CellData>")
    if lines is None:  # one vertex cell per point, so that points show without a glyph
        ids = np.arange(len(points))
        parts += ["<Verts>", _array("connectivity", ids), _array("offsets", ids + 1), "</Verts>"]
    else:
        parts += ["<Lines>", _array("connectivity", np.asarray(lines, dtype=np.int64).ravel()),
                  _array("offsets", 2 * np.arange(1, n_lines + 1)), "</Lines>"]
    parts += ["</Piece>", "</PolyData>", "</VTKFile>", ""]
    with atomic_path(path) as tmp:
        tmp.write_text("\n".join(parts))
    return pathlib.Path(path)


def write_particles(scene, path):
    """particles .vtp of ``scene`` at ``path`` (see the module doc for the arrays)."""
    return _vtp(path, np.asarray(scene.pos), {
        "radius": np.asarray(scene.radius), "velocity": np.asarray(scene.vel), "kc": np.asarray(scene.kc),
        "healed": np.asarray(scene.healed).astype(np.int32), "material": np.asarray(scene.material).astype(np.int32)})


def _mix(a, b):
    return np.where((a > 0) & (b > 0), 2 * a * b / np.where(a + b > 0, a + b, 1), 0.0)


def contact_table(scene) -> dict:
    """The touching particle-particle contacts as numpy arrays: i, j, branch (M,3) = r_i - r_j
    (nearest image) [mm], delta, delta_max [mm], fn [1e3 N] (derived, module doc), healed_partners."""
    pairs = np.asarray(scene.contact_pairs)
    dmax = np.asarray(scene.contact_delta_max)
    touching = dmax > 0
    pairs, dmax = pairs[touching], dmax[touching]
    i, j = pairs[:, 0].astype(np.int64), pairs[:, 1].astype(np.int64)
    pos, a = np.asarray(scene.pos), np.asarray(scene.radius)
    branch = pos[i] - pos[j]
    if scene.periodic:
        size = np.asarray(scene.cell_size)
        branch -= size * np.round(branch / size)
    dist = np.linalg.norm(branch, axis=1)
    delta = a[i] + a[j] - dist
    mats = scene.materials
    mat = np.asarray(scene.material)
    field = lambda name: np.array([getattr(m, name) for m in mats])[mat]  # noqa: E731 (per particle)
    k1, k2, phi = _mix(field("k1")[i], field("k1")[j]), _mix(field("k2")[i], field("k2")[j]), field("phi_f")[i]
    kc = _mix(np.asarray(scene.kc)[i], np.asarray(scene.kc)[j])
    a12 = 2 * a[i] * a[j] / (a[i] + a[j])
    dstar = k2 / (k2 - k1) * phi * a12
    kstar = k1 + (k2 - k1) * np.minimum(dmax, dstar) / dstar
    d0 = (1 - k1 / kstar) * dmax
    fn = np.maximum(kstar * (delta - d0), -kc * np.maximum(delta, 0.0))
    fn = np.where(delta > 0, fn, 0.0)
    healed = np.asarray(scene.healed)
    return {"i": i, "j": j, "branch": branch, "delta": delta, "delta_max": dmax, "fn": fn,
            "healed_partners": (healed[i] + healed[j]).astype(np.int32)}


def write_contacts(scene, path):
    """contacts .vtp of ``scene`` at ``path``: one line from centre i to centre j (its nearest image)."""
    c = contact_table(scene)
    pos = np.asarray(scene.pos)
    m = len(c["i"])
    points = np.empty((2 * m, 3))
    points[0::2] = pos[c["i"]]
    points[1::2] = pos[c["i"]] - c["branch"]
    return _vtp(path, points, lines=np.arange(2 * m).reshape(m, 2),
                cell_data={k: c[k] for k in ("delta", "delta_max", "fn", "healed_partners")})


def write_pvd(path, entries):
    """ParaView collection ``path`` of ``entries``: (time [µs], part, file relative to path)."""
    rows = "\n".join(f'<DataSet timestep="{t:.10g}" group="" part="{part}" file="{xml.sax.saxutils.escape(str(f))}"/>'
                     for t, part, f in entries)
    with atomic_path(path) as tmp:
        tmp.write_text('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
                       f"<Collection>\n{rows}\n</Collection>\n</VTKFile>\n")
    return pathlib.Path(path)


class VtkRecorder:
    """Snapshots of a scene every ``every`` steps (and whenever :meth:`snapshot` is called) into
    folder ``out``: ``rec(scene)`` writes one if at least ``every`` steps passed since the last
    (the first call always writes) and returns False, so it serves as, or inside, a run's
    ``until`` callback: ``scene.run(n, until=lambda: rec(scene), check_every=every)``.
    ``contacts=False``: particles only."""

    def __init__(self, out, every: int = 10000, contacts: bool = True):
        if int(every) != every or every < 1:
            raise ValueError(f"every = {every} is invalid: must be an integer >= 1 [steps]")
        self.out, self.every, self.contacts = pathlib.Path(out), int(every), contacts
        self.entries, self.last_step = [], None

    def __call__(self, scene) -> bool:
        if self.last_step is None or scene.step - self.last_step >= self.every:
            self.snapshot(scene)
        return False

    def snapshot(self, scene):
        """Write snapshot number len(entries) now, and rewrite series.pvd."""
        k = len(self.entries) // (2 if self.contacts else 1)
        write_particles(scene, self.out / f"particles_{k:05d}.vtp")
        self.entries.append((scene.time, 0, f"particles_{k:05d}.vtp"))
        if self.contacts:
            write_contacts(scene, self.out / f"contacts_{k:05d}.vtp")
            self.entries.append((scene.time, 1, f"contacts_{k:05d}.vtp"))
        write_pvd(self.out / "series.pvd", self.entries)
        self.last_step = scene.step


def read_vtp(path) -> dict:
    """The arrays of a .vtp written here, by name ('Points' included), as numpy arrays."""
    import xml.etree.ElementTree as ET

    out = {}
    for da in ET.parse(path).getroot().iter("DataArray"):
        kind = np.int64 if da.get("type") == "Int32" else float
        values = np.array((da.text or "").split(), dtype=kind)
        ncomp = int(da.get("NumberOfComponents", "1"))
        out[da.get("Name")] = values.reshape(-1, ncomp) if ncomp > 1 else values
    return out
