"""healdem.vtk: ParaView snapshots written by healdem itself (no YADE, no vtk package needed):
binary VTK XML PolyData checked by an independent decoder here (and by VTK's own reader where
the vtk package is installed), the walls as a box, the series with its initial state, the file
names the docs give, and a series resumed from a checkpoint."""
import base64
import pathlib
import re
import struct
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import healdem as hd
from healdem import vtk

ROOT = pathlib.Path(__file__).resolve().parents[2]


def lattice_scene(pitch=0.0097, radius=0.005):
    s = hd.Scene()
    s.add_material(hd.HealMat(mu=0.0, kc=1.0))
    g = (np.arange(3) + 0.5) * pitch
    pos = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T
    s.add_spheres(pos, np.full(len(pos), radius), velocities=np.tile([1e-4, 0, 0], (len(pos), 1)))
    s.set_periodic([3 * pitch] * 3)
    s.engines = [hd.ForceResetter(), hd.Collider(), hd.InteractionLoop(), hd.NewtonIntegrator()]
    s.dt = 1e-5
    s.log = None
    return s


def boxed_scene():
    """27 touching spheres on a lattice in a box of three different edges whose walls press
    them (0.5 GPa): every wall loaded, moving."""
    s = hd.Scene()
    s.add_material(hd.HealMat(mu=0.0, kc=0.0))
    a, pitch = 0.005, 0.01
    g = a + np.arange(3) * pitch
    pos = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T
    s.add_spheres(pos, np.full(len(pos), a))
    hi = 2 * a + 2 * pitch
    s.set_box([1e-5, 2e-5, 3e-5], [hi - 1e-5, hi - 2e-5, hi - 3e-5])
    for w in s.walls:
        w.set_pressure(hd.Schedule.constant(0.5))
    s.engines = [hd.ForceResetter(), hd.Collider(), hd.InteractionLoop(), hd.BackgroundDamping(gamma_b=1e-3),
                 hd.WallController(), hd.NewtonIntegrator()]
    s.log = None
    return s


def decode_by_hand(path):
    """An independent reading of a binary VTK XML file: every DataArray's base64 text decoded
    into [UInt64 byte count][little-endian values] with struct and numpy, checked, by name."""
    root = ET.parse(path).getroot()
    assert root.get("type") == "PolyData" and root.get("byte_order") == "LittleEndian"
    assert root.get("header_type") == "UInt64" and root.get("version") == "1.0"
    fmt = {"Float64": "<d", "Int32": "<i", "Int64": "<q"}
    out = {}
    for da in root.iter("DataArray"):
        assert da.get("format") == "binary", da.get("Name")
        raw = base64.b64decode(da.text.strip(), validate=True)
        (nbytes,) = struct.unpack("<Q", raw[:8])
        body = raw[8:]
        assert nbytes == len(body), da.get("Name")
        code = fmt[da.get("type")]
        n = nbytes // struct.calcsize(code)
        values = np.array(struct.unpack("<" + code[1] * n, body))
        ncomp = int(da.get("NumberOfComponents"))
        out[da.get("Name")] = values.reshape(-1, ncomp) if ncomp > 1 else values
    return root, out


def test_particles_and_contacts_round_trip(tmp_path):
    s = lattice_scene()
    s.run(1)
    s.healed[0] = 1
    vtk.write_particles(s, tmp_path / "p.vtp")
    vtk.write_contacts(s, tmp_path / "c.vtp")
    p = vtk.read_vtp(tmp_path / "p.vtp")
    np.testing.assert_array_equal(p["radius"], s.radius)
    np.testing.assert_array_equal(p["Points"], s.pos)       # binary: the doubles themselves
    np.testing.assert_array_equal(p["velocity"], s.vel)
    assert p["healed"].tolist() == [1] + [0] * 26
    assert p["step"].tolist() == [1] and p["TimeValue"].tolist() == [s.time]
    c = vtk.read_vtp(tmp_path / "c.vtp")
    # a 3x3x3 periodic cubic lattice: 3 bonds per sphere, 81 contacts, each of overlap 2a - pitch
    assert len(c["delta"]) == 81
    np.testing.assert_allclose(c["delta"], 0.01 - 0.0097, rtol=1e-6)
    np.testing.assert_allclose(c["fn"], 2.5 * (0.01 - 0.0097), rtol=1e-6)  # virgin loading: k1 δ
    assert sorted(set(c["healed_partners"].tolist())) == [0, 1]
    lengths = np.linalg.norm(c["Points"][0::2] - c["Points"][1::2], axis=1)  # lines to the nearest image
    np.testing.assert_allclose(lengths, 0.0097, rtol=1e-6)


def test_files_are_binary_and_decode_independently(tmp_path):
    s = lattice_scene()
    s.run(1)
    s.healed[3] = 1
    vtk.write_particles(s, tmp_path / "p.vtp")
    vtk.write_contacts(s, tmp_path / "c.vtp")
    root, p = decode_by_hand(tmp_path / "p.vtp")
    piece = root.find("PolyData/Piece")
    assert (piece.get("NumberOfPoints"), piece.get("NumberOfVerts"), piece.get("NumberOfLines")) == ("27", "27", "0")
    np.testing.assert_array_equal(p["Points"], s.pos)
    np.testing.assert_array_equal(p["velocity"], s.vel)
    np.testing.assert_array_equal(p["radius"], s.radius)
    assert p["healed"].tolist() == [0, 0, 0, 1] + [0] * 23
    assert p["connectivity"].tolist() == list(range(27)) and p["offsets"].tolist() == list(range(1, 28))
    assert p["TimeValue"].tolist() == [s.time] and p["step"].tolist() == [1]
    assert {da.get("Name"): da.get("type") for da in root.iter("DataArray")}["healed"] == "Int32"
    _, c = decode_by_hand(tmp_path / "c.vtp")
    assert len(c["delta"]) == 81 and c["connectivity"].tolist() == list(range(162))
    assert c["offsets"].tolist() == list(range(2, 163, 2))
    # the module's reader agrees with this one on every array of both files
    for f, mine in (("p.vtp", p), ("c.vtp", c)):
        theirs = vtk.read_vtp(tmp_path / f)
        assert sorted(theirs) == sorted(mine)
        for name in mine:
            np.testing.assert_array_equal(theirs[name], mine[name])


def test_walls_are_the_box_faces_with_their_loads(tmp_path):
    s = boxed_scene()
    s.run(300)
    vtk.write_walls(s, tmp_path / "w.vtp")
    root, w = decode_by_hand(tmp_path / "w.vtp")
    piece = root.find("PolyData/Piece")
    assert (piece.get("NumberOfPoints"), piece.get("NumberOfPolys")) == ("8", "6")
    walls = s.walls
    assert [x.name for x in walls] == ["x-", "x+", "y-", "y+", "z-", "z+"]
    assert w["wall"].tolist() == list(range(6))
    assert w["axis"].tolist() == [0, 0, 1, 1, 2, 2] and w["side"].tolist() == [-1, 1] * 3
    np.testing.assert_array_equal(w["position"], [x.position for x in walls])
    np.testing.assert_array_equal(w["stress"], [x.stress for x in walls])
    np.testing.assert_array_equal(w["load"], [x.load for x in walls])
    assert all(x.stress > 0 for x in walls) and w["contacts"].tolist() == [x.contacts for x in walls]
    # each quad lies in its wall's plane at the wall's current position and spans the box
    lo = np.array([s.wall(f"{a}-").position for a in "xyz"])
    hi = np.array([s.wall(f"{a}+").position for a in "xyz"])
    assert lo.tolist() != [1e-5, 2e-5, 3e-5]      # the walls moved: the box is where they are now
    quads = w["connectivity"].reshape(6, 4)
    assert w["offsets"].tolist() == [4, 8, 12, 16, 20, 24]
    for k, x in enumerate(walls):
        corners = w["Points"][quads[k]]
        np.testing.assert_array_equal(corners[:, x.axis], np.full(4, x.position))
        others = [a for a in range(3) if a != x.axis]
        np.testing.assert_array_equal(corners[:, others].min(axis=0), lo[others])
        np.testing.assert_array_equal(corners[:, others].max(axis=0), hi[others])
        assert len({tuple(c) for c in corners}) == 4
    with pytest.raises(ValueError, match="no walls"):
        vtk.write_walls(lattice_scene(), tmp_path / "none.vtp")


def test_vtk_own_reader_reads_every_file(tmp_path):
    """VTK's XML reader (the one ParaView uses) reads the files to the same arrays."""
    pytest.importorskip("vtkmodules.vtkIOXML", reason="the vtk package is not installed (apt-get install python3-vtk9)")
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkIOXML import vtkXMLPolyDataReader

    s = boxed_scene()
    s.run(200)
    rec = vtk.VtkRecorder(tmp_path / "vtk", every=100)
    rec.snapshot(s)
    for kind, cells in (("particles", (27, 0, 0)), ("contacts", None), ("walls", (0, 0, 6))):
        path = tmp_path / "vtk" / f"{kind}_00000.vtp"
        r = vtkXMLPolyDataReader()
        r.SetFileName(str(path))
        r.Update()
        assert r.GetErrorCode() == 0
        o = r.GetOutput()
        mine = vtk.read_vtp(path)
        np.testing.assert_array_equal(vtk_to_numpy(o.GetPoints().GetData()), mine["Points"])
        if cells is not None:
            assert (o.GetNumberOfVerts(), o.GetNumberOfLines(), o.GetNumberOfPolys()) == cells
        else:
            assert o.GetNumberOfLines() == len(mine["delta"]) > 0
        for data in (o.GetPointData(), o.GetCellData(), o.GetFieldData()):
            for i in range(data.GetNumberOfArrays()):
                np.testing.assert_array_equal(vtk_to_numpy(data.GetArray(i)), mine[data.GetArrayName(i)])
        assert o.GetFieldData().GetArray("step").GetValue(0) == 200


def documented_names(text):
    return set(re.findall(r"\b(\w+)_<k>\.vtp", text))


def test_recorder_series_starts_at_the_initial_state_with_the_documented_names(tmp_path):
    s = boxed_scene()
    rec = vtk.VtkRecorder(tmp_path / "vtk", every=10)
    rec.start(s)                                           # step 0, before the run
    s.run(35, until=lambda: rec(s), check_every=5)          # 10, 20, 30
    rec.snapshot(s)                                        # 35
    root = ET.parse(tmp_path / "vtk" / "series.pvd").getroot()
    files = [d.get("file") for d in root.iter("DataSet")]
    kinds = ("particles", "contacts", "walls")
    assert files == [f"{kind}_{k:05d}.vtp" for k in range(5) for kind in kinds]
    assert [d.get("part") for d in root.iter("DataSet")] == ["0", "1", "2"] * 5
    times = [float(d.get("timestep")) for d in root.iter("DataSet")][::3]
    assert times[0] == 0.0 and [s_["step"] for s_ in rec.snapshots] == [0, 10, 20, 30, 35]
    assert times[-1] == s.time                             # the times written in full precision
    first = vtk.read_vtp(tmp_path / "vtk" / "particles_00000.vtp")
    assert first["step"].tolist() == [0] and not np.any(first["velocity"])  # the initial state
    for f in files:
        assert ET.parse(tmp_path / "vtk" / f).getroot().get("type") == "PolyData"
    assert sorted(p.name for p in (tmp_path / "vtk").iterdir()) == sorted(files + ["series.pvd"])  # nothing else
    # every name the module's doc and doc/yade.md give is one written here, and every kind written is documented
    for text in (vtk.__doc__, (ROOT / "doc" / "yade.md").read_text()):
        assert documented_names(text) == set(kinds)
        assert "particles_00000.vtp" in text and "series.pvd" in text


def test_recorder_without_walls_or_contacts(tmp_path):
    s = lattice_scene()                                    # periodic: no walls
    rec = vtk.VtkRecorder(tmp_path / "a", every=5)
    rec.start(s)
    assert [f for _, _, f in rec.entries] == ["particles_00000.vtp", "contacts_00000.vtp"]
    rec = vtk.VtkRecorder(tmp_path / "b", every=5, contacts=False)
    b = boxed_scene()
    rec.start(b)
    assert rec.entries == [(0.0, 0, "particles_00000.vtp"), (0.0, 1, "walls_00000.vtp")]


def test_recorder_resumes_a_series_from_a_checkpoint(tmp_path):
    """A run recorded to step 40 and cut short; resumed from its checkpoint at step 20, a new
    recorder on the same folder keeps snapshots 0..20, writes 20 again (not twice), drops 30
    and 40 (the cut run's) and goes on from there: one series, numbered 0, 1, 2, ..."""
    s = boxed_scene()
    rec = vtk.VtkRecorder(tmp_path / "vtk", every=10)
    rec.start(s)
    s.run(20, until=lambda: rec(s), check_every=5)
    s.save(str(tmp_path / "checkpoint.hdem"))
    s.run(20, until=lambda: rec(s), check_every=5)
    assert [x["step"] for x in rec.snapshots] == [0, 10, 20, 30, 40]
    first_at_10 = (tmp_path / "vtk" / "particles_00001.vtp").read_bytes()

    r = hd.Scene.load(str(tmp_path / "checkpoint.hdem"))
    r.log = None
    assert r.step == 20
    resumed = vtk.VtkRecorder(tmp_path / "vtk", every=10)
    assert [x["k"] for x in resumed.snapshots] == [0, 1, 2, 3, 4] and resumed.last_step == 40
    resumed.start(r)                                      # as a resumed compression would: the state it starts from
    assert [x["step"] for x in resumed.snapshots] == [0, 10, 20]
    r.run(25, until=lambda: resumed(r), check_every=5)
    assert [x["step"] for x in resumed.snapshots] == [0, 10, 20, 30, 40]
    entries = vtk.read_pvd(tmp_path / "vtk" / "series.pvd")
    assert [f for _, _, f in entries] == [f"{kind}_{k:05d}.vtp" for k in range(5)
                                         for kind in ("particles", "contacts", "walls")]
    times = [t for t, _, _ in entries][::3]
    assert times == sorted(set(times))                    # one snapshot per time, in order
    assert (tmp_path / "vtk" / "particles_00001.vtp").read_bytes() == first_at_10  # kept, not rewritten
    assert vtk.read_vtp(tmp_path / "vtk" / "particles_00004.vtp")["step"].tolist() == [40]
    # the resumed run's snapshot at 40 equals the uncut run's (a deterministic engine)
    np.testing.assert_array_equal(vtk.read_vtp(tmp_path / "vtk" / "particles_00004.vtp")["Points"], s.pos)
    # resume=False starts a new series in the folder
    fresh = vtk.VtkRecorder(tmp_path / "vtk", every=10, resume=False)
    fresh.start(r)
    assert [f for _, _, f in vtk.read_pvd(tmp_path / "vtk" / "series.pvd")][0] == "particles_00000.vtp"
    assert len(vtk.read_pvd(tmp_path / "vtk" / "series.pvd")) == 3


def test_read_vtp_reads_the_earlier_ascii_files(tmp_path):
    (tmp_path / "old.vtp").write_text(
        '<?xml version="1.0"?>\n<VTKFile type="PolyData" version="0.1" byte_order="LittleEndian">\n<PolyData>\n'
        '<Piece NumberOfPoints="2" NumberOfVerts="2" NumberOfLines="0" NumberOfStrips="0" NumberOfPolys="0">\n'
        '<Points>\n<DataArray type="Float64" Name="Points" NumberOfComponents="3" format="ascii">0 0 0 1 2 3'
        '</DataArray>\n</Points>\n<PointData>\n<DataArray type="Int32" Name="healed" NumberOfComponents="1" '
        'format="ascii">0 1</DataArray>\n</PointData><CellData>\n</CellData>\n</Piece>\n</PolyData>\n</VTKFile>\n')
    old = vtk.read_vtp(tmp_path / "old.vtp")
    assert old["Points"].tolist() == [[0, 0, 0], [1, 2, 3]] and old["healed"].tolist() == [0, 1]


def test_recorder_refuses_a_bad_interval(tmp_path):
    with pytest.raises(ValueError, match="every = 0 is invalid"):
        vtk.VtkRecorder(tmp_path, every=0)
