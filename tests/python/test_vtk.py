"""healdem.vtk: ParaView snapshots written by healdem itself (no YADE, no vtk package)."""
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import healdem as hd
from healdem import vtk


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


def test_particles_and_contacts_round_trip(tmp_path):
    s = lattice_scene()
    s.run(1)
    s.healed[0] = 1
    vtk.write_particles(s, tmp_path / "p.vtp")
    vtk.write_contacts(s, tmp_path / "c.vtp")
    p = vtk.read_vtp(tmp_path / "p.vtp")
    np.testing.assert_array_equal(p["radius"], s.radius)
    np.testing.assert_allclose(p["Points"], s.pos, rtol=1e-9)
    np.testing.assert_allclose(p["velocity"], s.vel, rtol=1e-9)
    assert p["healed"].tolist() == [1] + [0] * 26
    c = vtk.read_vtp(tmp_path / "c.vtp")
    # a 3x3x3 periodic cubic lattice: 3 bonds per sphere, 81 contacts, each of overlap 2a - pitch
    assert len(c["delta"]) == 81
    np.testing.assert_allclose(c["delta"], 0.01 - 0.0097, rtol=1e-6)
    np.testing.assert_allclose(c["fn"], 2.5 * (0.01 - 0.0097), rtol=1e-6)  # virgin loading: k1 δ
    assert sorted(set(c["healed_partners"].tolist())) == [0, 1]
    lengths = np.linalg.norm(c["Points"][0::2] - c["Points"][1::2], axis=1)  # lines to the nearest image
    np.testing.assert_allclose(lengths, 0.0097, rtol=1e-6)


def test_recorder_writes_a_series_paraview_can_open(tmp_path):
    s = lattice_scene()
    rec = vtk.VtkRecorder(tmp_path / "vtk", every=10)
    s.run(35, until=lambda: rec(s), check_every=5)
    root = ET.parse(tmp_path / "vtk" / "series.pvd").getroot()
    files = [d.get("file") for d in root.iter("DataSet")]
    assert files == [f"{kind}_{k:05d}.vtp" for k in range(4) for kind in ("particles", "contacts")]  # steps 5, 15, 25, 35
    times = [float(d.get("timestep")) for d in root.iter("DataSet")][::2]
    assert times == pytest.approx([5e-5, 15e-5, 25e-5, 35e-5], rel=1e-6)
    for f in files:
        assert ET.parse(tmp_path / "vtk" / f).getroot().get("type") == "PolyData"
    assert not list((tmp_path / "vtk").glob(".*.tmp*"))  # atomic writes left no temporary files


def test_recorder_refuses_a_bad_interval(tmp_path):
    with pytest.raises(ValueError, match="every = 0 is invalid"):
        vtk.VtkRecorder(tmp_path, every=0)
