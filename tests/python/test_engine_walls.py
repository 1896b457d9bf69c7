"""Walls: pressure control against analytic equilibria, prescribed motion, stresses."""
import numpy as np
import pytest

import healdem
from scenes import engines, lattice_in_box


def sphere_between_z_walls(pressure, ramp=0.3, radius=0.005):
    mat = healdem.HealMat(kc=0.0, mu=0.0)
    s = healdem.Scene()
    s.add_material(mat)
    s.add_spheres([[0.05, 0.05, radius + 1e-4]], [radius])
    s.set_box([0, 0, 0], [0.1, 0.1, 2 * radius + 4e-4])
    s.wall("z+").set_pressure(healdem.Schedule.cosine_ramp(0.0, pressure, 0.0, ramp))
    s.engines = engines(damping=healdem.BackgroundDamping())
    return s, mat


def test_sphere_under_a_pressure_wall_reaches_the_analytic_equilibrium():
    """Force balance: both contacts carry p A; a slow monotonic ramp keeps them on virgin
    loading, so each overlap is p A / k1 (A = 0.1 × 0.1, the face between the x and y walls)."""
    p = 0.025
    s, mat = sphere_between_z_walls(p)
    s.run(until=lambda: s.time > 0.8)
    area = 0.1 * 0.1
    top, bottom = s.wall("z+"), s.wall("z-")
    assert top.area == pytest.approx(area, rel=1e-12)
    assert top.load == pytest.approx(p * area, rel=1e-6)
    assert bottom.load == pytest.approx(p * area, rel=1e-6)
    assert top.stress == pytest.approx(p, rel=1e-6)
    delta = p * area / mat.k1
    assert s.pos[0, 2] == pytest.approx(0.005 - delta, rel=1e-6)
    assert top.position == pytest.approx(0.010 - 2 * delta, rel=1e-6)
    assert top.mass == pytest.approx(s.mass[0])  # default: M / N^(1/3) with N = 1


def test_six_pressure_walls_compress_a_loose_packing_to_stress_p():
    """The paper's first preparation step in small: frictionless, non-adhesive spheres on a loose
    lattice, all six walls at p1 = 0.5, until quiet: every wall carries exactly p."""
    p = 0.5
    s = lattice_in_box(5, material=healdem.HealMat(kc=0.0, mu=0.0), velocity=0.01)
    for w in s.walls:
        w.set_pressure(healdem.Schedule.cosine_ramp(0.0, p, 0.0, 0.02))
    rec = healdem.Recorder(interval=500)
    s.engines = engines(damping=healdem.BackgroundDamping(), recorder=rec)
    s.run(until=lambda: s.time > 0.7, check_every=500)
    table = rec.table()
    for w in s.walls:
        assert w.stress == pytest.approx(p, rel=1e-4), w.name
    assert table["volume_fraction"][-1] > 0.5  # compacted from the loose lattice (0.30)
    assert table["ekin_trans"][-1] < 1e-9 * table["ekin_trans"].max()
    assert s.n_contacts > 125  # a connected packing


def test_prescribed_motion_follows_its_schedule():
    s = lattice_in_box(3, material=healdem.HealMat(kc=0.0))
    x0 = s.wall("x+").position
    motion = healdem.Schedule.cosine(x0, -0.004, 0.2)  # δw(t) = (A/2)(1 - cos(2π t/τ))
    s.wall("x+").set_motion(motion)
    rec = healdem.Recorder(interval=100)
    s.engines = engines(recorder=rec)
    s.run(4000)
    t = rec.table()
    # The recorded wall position is the one used for the forces at t.
    np.testing.assert_allclose(t["x+_position"], [motion(ti) for ti in t["t"]], rtol=0, atol=1e-15)
    assert s.wall("x+").velocity == pytest.approx((motion(s.time) - motion(s.time - s.dt)) / s.dt, rel=1e-9)
    box0 = t["box_x"][0]
    np.testing.assert_allclose(t["strain_x"], (box0 - t["box_x"]) / box0)


def test_a_wall_driven_onto_a_resting_sphere_finds_it_at_the_step_it_touches():
    """The wall loads come from each wall's Verlet list (Collider): a wall that moves towards a
    sphere far beyond the skin must refresh it in time. The contact starts at the first step at
    which the wall, moving at v from x0, has passed x_sphere + a (computed here, not by the engine)."""
    import math

    s = healdem.Scene()
    s.add_material(healdem.HealMat(kc=0.0, mu=0.0))
    s.add_spheres([[0.05, 0.05, 0.05]], [0.005])
    s.set_box([0, 0, 0], [0.1, 0.1, 0.1])
    s.engines = engines()
    s.log = None
    s.dt = 5e-6
    x0, v = 0.1, -0.5                                   # 0.5 mm/µs: 2.5e-6 mm per step, skin 1e-3
    s.wall("x+").set_motion(healdem.Schedule.linear(x0, v, 0.0))
    contact_steps = []
    for _ in range(20000):
        s.run(1)
        if s.wall("x+").contacts:
            contact_steps.append(s.step)
            break
    # the loop loads the wall at its position x(t) of step k-1 -> first k with x0 + v (k-1) dt < 0.055
    first = math.floor((0.055 - x0) / (v * s.dt)) + 2
    assert contact_steps and abs(contact_steps[0] - first) <= 1, (contact_steps, first)
    assert s.engines[1].rebuilds <= 2                   # found by the wall's list, not by pair rebuilds
