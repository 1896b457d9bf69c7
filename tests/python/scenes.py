"""Scenes shared by the engine tests (not a test module)."""
import pathlib

import numpy as np

import healdem

BENCH = pathlib.Path(__file__).resolve().parents[2] / "scripts" / "data" / "packing_1728_periodic.txt"


def with_checksum(data):
    """A state file's bytes with its trailing FNV-1a 64 checksum made anew (doc/state-format.md),
    for tests that edit a file and want it refused for its content, not its checksum."""
    import struct

    h = 1469598103934665603
    for b in data[:-8]:
        h = ((h ^ b) * 1099511628211) & 0xFFFFFFFFFFFFFFFF
    return bytes(data[:-8]) + struct.pack("<Q", h)


def read_packing(path=BENCH):
    """Positions (N,3), radii (N,) and periodic box (3,) of a packing file in the reference format (scripts/data/README.md)."""
    with open(path) as f:
        header = f.readline()
    box = np.array([float(x) for x in header.split("L=")[1].split("(")[0].split()])
    data = np.loadtxt(path)
    return data[:, :3], data[:, 3], box


def engines(damping=None, recorder=None, collider=None, general=False, adopt=False):
    e = [healdem.ForceResetter(), collider or healdem.Collider(),
         healdem.InteractionLoop(general_kernel=general, adopt_overlaps=adopt)]
    if damping is not None:
        e.append(damping)
    e += [healdem.WallController(), healdem.NewtonIntegrator()]
    if recorder is not None:
        e.append(recorder)
    return e


def two_spheres(distance, material=None, adopt=False):
    """Two spheres of radius 0.005 mm on the x axis, their centres `distance` [mm] apart, silent."""
    s = healdem.Scene()
    s.add_material(material or healdem.HealMat())
    s.add_spheres([[0, 0, 0], [distance, 0, 0]], [0.005, 0.005])
    s.engines = engines(adopt=adopt)
    s.log = None
    return s


def periodic_packing(material=None, velocity=0.0, spin=0.0, seed=1, **engine_kw):
    """The shared reference packing in its periodic cell, with random velocities [mm/µs] and
    spins [1/µs] of the given scale."""
    pos, radii, box = read_packing()
    s = healdem.Scene()
    s.add_material(material or healdem.HealMat())
    s.add_spheres(pos, radii)
    s.set_periodic(box)
    rng = np.random.default_rng(seed)
    s.vel[:] = velocity * rng.standard_normal((s.n, 3))
    s.angvel[:] = spin * rng.standard_normal((s.n, 3))
    s.engines = engines(**engine_kw)
    return s


def lattice_in_box(n_side=5, gap=0.2, material=None, seed=2, velocity=0.0):
    """n_side³ spheres of radius ~a0 on a cubic lattice inside six fixed walls, not touching."""
    rng = np.random.default_rng(seed)
    a0 = 0.005
    pitch = 2 * a0 * (1 + gap)
    grid = (np.arange(n_side) + 0.5) * pitch
    pos = np.array(np.meshgrid(grid, grid, grid, indexing="ij")).reshape(3, -1).T
    radii = a0 * (1 + 0.05 * rng.uniform(-1, 1, len(pos)))
    s = healdem.Scene()
    s.add_material(material or healdem.HealMat())
    s.add_spheres(pos, radii, velocities=velocity * rng.standard_normal(pos.shape))
    s.set_box([0, 0, 0], [n_side * pitch] * 3)
    return s
