"""The run's spatial order (doc/threads.md "Spatial order") is invisible: a shuffled input gives
the numbers of the sorted one, bit for bit, mapped back; any thread count gives the same numbers
with it; the particle arrays stay live views in the user's order."""
import numpy as np
import pytest

import healdem
from scenes import engines, read_packing

PARTICLE = ("pos", "vel", "angvel", "force", "torque", "kc")


def packing(order, threads=1, velocity=0.05, spin=20.0, **engine_kw):
    """The reference packing (adhesion, friction, both dashpots, background damping), its
    particles in `order` (position k holds the file's particle order[k])."""
    pos, radii, box = read_packing()
    rng = np.random.default_rng(3)
    vel, angvel = velocity * rng.standard_normal(pos.shape), spin * rng.standard_normal(pos.shape)
    s = healdem.Scene()
    s.log = None
    s.add_material(healdem.HealMat())
    s.add_spheres(pos[order], radii[order], velocities=vel[order])
    s.angvel[:] = angvel[order]
    s.set_periodic(box)
    s.engines = engines(damping=healdem.BackgroundDamping(), **engine_kw)
    s.threads = threads
    return s


def walled(order, threads=1):
    """Adhesive, frictional spheres on a jittered lattice, pushed together by six pressure walls
    (one adhesive), with a recorder."""
    rng = np.random.default_rng(4)
    a0, n = 0.005, 6
    grid = (np.arange(n) + 0.5) * 2.04 * a0
    pos = np.array(np.meshgrid(grid, grid, grid, indexing="ij")).reshape(3, -1).T
    pos += 1e-4 * rng.uniform(-1, 1, pos.shape)
    radii = a0 * (1 + 0.05 * rng.uniform(-1, 1, len(pos)))
    vel = 0.02 * rng.standard_normal(pos.shape)
    s = healdem.Scene()
    s.log = None
    s.add_material(healdem.HealMat())
    s.add_spheres(pos[order], radii[order], velocities=vel[order])
    s.set_box([0, 0, 0], [n * 2.04 * a0] * 3)
    for w in s.walls:
        w.set_pressure(healdem.Schedule.cosine_ramp(0.0, 0.5, 0.0, 0.01))
    s.wall("x+").kc = 2.0
    s.engines = engines(damping=healdem.BackgroundDamping(), recorder=healdem.Recorder(interval=50))
    s.threads = threads
    return s


def assert_same_particles(a, order_a, b, order_b):
    """Scenes a and b hold the same particles in the orders given: identical numbers."""
    back_a, back_b = np.argsort(order_a), np.argsort(order_b)
    for name in PARTICLE:
        assert np.array_equal(getattr(a, name)[back_a], getattr(b, name)[back_b]), f"{name} differs"


def contacts(s, order):
    """The contacts (pairs in the file's numbering, sorted) with their δmax."""
    pairs = np.sort(np.asarray(order)[s.contact_pairs], axis=1)
    keep = s.contact_delta_max > 0
    pairs, dm = pairs[keep], s.contact_delta_max[keep]
    idx = np.lexsort((pairs[:, 1], pairs[:, 0]))
    return pairs[idx], dm[idx]


def test_a_shuffled_periodic_packing_gives_the_numbers_of_the_sorted_one():
    n = len(read_packing()[0])
    sorted_order, shuffled = np.arange(n), np.random.default_rng(5).permutation(n)
    a = packing(sorted_order, collider=healdem.Collider(rebuild_every=7))
    b = packing(shuffled, collider=healdem.Collider(rebuild_every=7))
    a.run(300)
    b.run(300)
    assert_same_particles(a, sorted_order, b, shuffled)
    pa, da = contacts(a, sorted_order)
    pb, db = contacts(b, shuffled)
    assert np.array_equal(pa, pb) and np.array_equal(da, db)
    # The user's order is kept: the views show the particles where the user put them.
    pos = read_packing()[0][shuffled]
    assert np.abs(b.pos - pos).max() < 0.01


def test_a_shuffled_walled_scene_gives_the_numbers_of_the_sorted_one():
    n = 216
    sorted_order, shuffled = np.arange(n), np.random.default_rng(6).permutation(n)
    a, b = walled(sorted_order), walled(shuffled)
    a.run(1200)
    b.run(1200)
    assert min(w.contacts for w in a.walls) > 0  # the walls did push
    assert_same_particles(a, sorted_order, b, shuffled)
    assert [w.position for w in a.walls] == [w.position for w in b.walls]
    assert [w.load for w in a.walls] == [w.load for w in b.walls]
    ta, tb = a.engines[-1].table(), b.engines[-1].table()
    for key in ta:
        assert np.array_equal(ta[key], tb[key]), key


@pytest.mark.parametrize("threads", [2, 3, 4])
def test_every_thread_count_gives_the_numbers_with_a_shuffled_order_and_a_rebuild_every_step(threads):
    n = len(read_packing()[0])
    shuffled = np.random.default_rng(7).permutation(n)
    one = packing(shuffled, collider=healdem.Collider(rebuild_every=1))
    many = packing(shuffled, threads=threads, collider=healdem.Collider(rebuild_every=1))
    one.run(120)
    many.run(120)
    assert many.engines[1].rebuilds >= 120
    assert_same_particles(one, shuffled, many, shuffled)


def test_the_order_made_afresh_inside_a_run_changes_no_number():
    """A hot gas in a periodic cell: its order decays, and is made afresh at steps 1000 and 2000
    (multiples of 1000 of the scene's step, wherever the runs start); runs in parts, another
    thread count and a shuffled input give the same numbers."""
    rng = np.random.default_rng(8)
    n, box = 216, 0.2
    pos = (np.array(np.meshgrid(*[np.arange(6)] * 3, indexing="ij")).reshape(3, -1).T + 0.5) * box / 6
    vel = 1.0 * rng.standard_normal((n, 3))

    def gas(order, threads=1):
        s = healdem.Scene()
        s.log = None
        s.add_material(healdem.HealMat())
        s.add_spheres(pos[order], np.full(n, 0.005), velocities=vel[order])
        s.set_periodic([box] * 3)
        s.engines = engines()
        s.dt = 5e-5
        s.threads = threads
        return s

    sorted_order, shuffled = np.arange(n), rng.permutation(n)
    whole = gas(sorted_order)
    whole.run(2100)
    assert whole.engines[1].reorders >= 2  # the first order and at least one made afresh
    pieces = gas(shuffled, threads=2)
    for _ in range(7):
        pieces.run(300)
    assert_same_particles(whole, sorted_order, pieces, shuffled)


def test_views_stay_live_across_runs_in_spatial_order():
    n = len(read_packing()[0])
    s = packing(np.random.default_rng(9).permutation(n))
    vel = s.vel
    s.run(20)
    vel[0] = 0.0  # a write into a view held across a run reaches the scene
    assert np.array_equal(s.vel[0], [0.0, 0.0, 0.0])
    s.run(1)
    assert not np.array_equal(vel[0], [0.0, 0.0, 0.0])  # and the view shows the run's result
