"""Bit-identical results: across thread counts, neighbour-list rebuild frequencies, kernels,
repeated runs, and an interruption through a state file."""
import numpy as np
import pytest

import healdem
from scenes import engines, lattice_in_box, periodic_packing

STATE = ("pos", "vel", "angvel", "force", "kc")


def snapshot(s):
    return {name: getattr(s, name).copy() for name in STATE} | {"time": s.time, "step": s.step}


def assert_identical(a, b):
    for name in STATE:
        assert np.array_equal(a[name], b[name]), f"{name} differs"
    assert a["time"] == b["time"] and a["step"] == b["step"]


def dynamic(threads=1, steps=400, **kw):
    s = periodic_packing(velocity=0.05, spin=20.0, damping=healdem.BackgroundDamping(), **kw)
    s.threads = threads
    s.run(steps)
    return s


def test_same_numbers_for_one_and_two_threads_and_from_run_to_run():
    one = snapshot(dynamic(threads=1))
    assert_identical(one, snapshot(dynamic(threads=1)))
    assert_identical(one, snapshot(dynamic(threads=2)))


@pytest.mark.parametrize("threads", [2, 3])
def test_threads_keep_the_numbers_through_rebuilds_every_step(threads):
    """Each rebuild re-plans the threads' shares and cross entries (3 threads: a thread that both
    produces and takes in cross entries); the numbers stay those of one thread."""
    one = dynamic(threads=1, steps=150, collider=healdem.Collider(rebuild_every=1))
    many = dynamic(threads=threads, steps=150, collider=healdem.Collider(rebuild_every=1))
    assert many.engines[1].rebuilds >= 150
    assert_identical(snapshot(one), snapshot(many))


def walled(threads):
    """Frictional, adhesive spheres pushed together by six pressure walls, with a recorder."""
    s = lattice_in_box(5, gap=0.02, material=healdem.HealMat(), velocity=0.02)
    for w in s.walls:
        w.set_pressure(healdem.Schedule.cosine_ramp(0.0, 0.5, 0.0, 0.01))
    s.wall("x+").kc = 2.0
    rec = healdem.Recorder(interval=50)
    s.engines = engines(damping=healdem.BackgroundDamping(), recorder=rec)
    s.threads = threads
    s.run(1500)
    return s, rec


def test_walls_and_recorders_give_the_same_numbers_on_every_thread_count():
    one, rec1 = walled(1)
    assert min(w.contacts for w in one.walls) > 0  # the walls did push
    for threads in (2, 3):
        many, rec = walled(threads)
        assert_identical(snapshot(one), snapshot(many))
        assert [w.position for w in one.walls] == [w.position for w in many.walls]
        assert [w.load for w in one.walls] == [w.load for w in many.walls]
        t1, t = rec1.table(), rec.table()
        assert t1.keys() == t.keys()
        for key in t1:
            assert np.array_equal(t1[key], t[key]), key


def test_wall_loads_are_the_same_when_the_team_drops_to_one_thread(monkeypatch):
    """The walls' loads are summed by the threads in turn (each from the running sums of the one
    before): a team that drops to one thread at its first window (HEALDEM_CROWDING=always) goes on
    summing alone and gives the numbers of one thread."""
    one, _ = walled(1)
    monkeypatch.setenv("HEALDEM_CROWDING", "always")
    crowded, _ = walled(2)
    assert crowded.crowded_drops >= 1
    assert_identical(snapshot(one), snapshot(crowded))
    assert [(w.load, w.contacts) for w in one.walls] == [(w.load, w.contacts) for w in crowded.walls]


def test_an_error_in_a_callback_ends_a_threaded_run_cleanly():
    s = periodic_packing(velocity=0.05)
    s.threads = 2
    with pytest.raises(ZeroDivisionError):
        s.run(10_000, until=lambda: 1 / 0, check_every=10)
    assert s.step == 10  # stopped at the first check, every thread with it
    s.run(5)  # and the scene runs on
    assert s.step == 15


def test_history_survives_neighbour_list_rebuilds():
    every = dynamic(collider=healdem.Collider(rebuild_every=1))
    rare = dynamic()
    assert every.engines[1].rebuilds >= 400 and rare.engines[1].rebuilds < 20
    assert_identical(snapshot(every), snapshot(rare))


def test_run_in_pieces_equals_one_run():
    pieces = periodic_packing(velocity=0.05, spin=20.0)
    for _ in range(4):
        pieces.run(100)
    whole = periodic_packing(velocity=0.05, spin=20.0)
    whole.run(400)
    assert_identical(snapshot(pieces), snapshot(whole))


@pytest.mark.parametrize("material", [
    healdem.HealMat(kc=0.0, mu=0.0),              # no adhesion, no friction
    healdem.HealMat(kc=0.0),                      # friction without adhesion
    healdem.HealMat(mu=0.0, gamma_n=0.0),         # adhesion, no friction, no viscosity
])
def test_specialised_kernels_give_the_numbers_of_the_general_one(material):
    def run(general):
        s = periodic_packing(material, velocity=0.05, general=general)
        s.run(300)
        return s

    special, general = run(False), run(True)
    assert special.engines[2].kernel != "general" and general.engines[2].kernel == "general"
    assert_identical(snapshot(special), snapshot(general))


def test_adhesive_walls_alone_leave_the_pairs_without_adhesion_and_give_the_general_kernels_numbers():
    """Adhesive, frictional pressure walls (kc_wall = 100) on particles without adhesion (kc = 0),
    as in the preparation's sintering: the pairs run a kernel without adhesion, the wall contacts
    an adhesive one, with the general kernel's numbers to the last bit."""
    def run(general):
        s = lattice_in_box(5, gap=0.05, velocity=0.02, material=healdem.HealMat(kc=0.0))
        for w in s.walls:
            w.kc, w.mu = 100.0, 0.5
            w.set_pressure(healdem.Schedule.cosine_ramp(0.0, 2.0, 0.0, 0.01))
        s.engines = engines(damping=healdem.BackgroundDamping(), general=general)
        s.run(4000)
        return s

    special, general = run(False), run(True)
    fx = special.active_effects()
    assert fx["adhesion"] and not fx["pair_adhesion"]
    assert special.engines[2].kernel.startswith("wall-adhesion friction") and general.engines[2].kernel == "general"
    assert_identical(snapshot(special), snapshot(general))
    assert np.array_equal(special.torque, general.torque)
    assert all(w.contacts > 0 for w in special.walls) and len(special.contact_pairs) > 0


def test_save_and_resume_is_bit_identical(tmp_path):
    uninterrupted = dynamic(steps=400)
    first = dynamic(steps=150)
    path = tmp_path / "state.hdem"
    first.save(str(path))
    assert [p.name for p in tmp_path.iterdir()] == ["state.hdem"]  # no temporary left behind
    resumed = healdem.Scene.load(str(path))
    assert [e.name for e in resumed.engines] == [e.name for e in first.engines]
    resumed.run(250)
    assert_identical(snapshot(uninterrupted), snapshot(resumed))
    np.testing.assert_array_equal(uninterrupted.contact_pairs, resumed.contact_pairs)
    np.testing.assert_array_equal(uninterrupted.contact_delta_max, resumed.contact_delta_max)
    np.testing.assert_array_equal(uninterrupted.contact_xi, resumed.contact_xi)


def test_rebalancing_works_with_a_rebuild_every_few_steps():
    """The shares follow the threads' measured speeds every 256 steps, counted across the re-plans
    that every rebuild makes (counted per plan, they never reached 256 with a rebuild every 10)."""
    s = periodic_packing(velocity=0.05, collider=healdem.Collider(rebuild_every=10))
    s.threads = 2
    s.run(1100)
    assert s.engines[1].rebuilds >= 100
    # (A crowded machine makes the run go on with one thread for a while: fewer checks then.)
    assert s.engines[2].rebalances == 1100 // 257 or s.crowded_drops > 0


@pytest.mark.parametrize("material", [healdem.HealMat(), healdem.HealMat(kc=0.0, mu=0.0, gamma_n=0.0),
                                      healdem.HealMat(kt=0.0, gamma_t=0.0), healdem.HealMat(kc=50.0)])
@pytest.mark.parametrize("general", [False, True])
@pytest.mark.parametrize("threads", [1, 2])
def test_the_vectorised_pair_loop_gives_the_numbers_of_the_one_pair_at_a_time_loop(material, general, threads,
                                                                                     monkeypatch):
    """The pair loop a vector register of pairs at a time (InteractionLoop.vectorised, the
    default) against one pair at a time: the same numbers to the last bit, on a dynamic packing
    whose contacts load, unload, stick, slip and (kc = 50) pull, with the healing engine's
    snapshots read; on two threads (never crowded onto one) with their cross pairs among the
    lanes."""
    monkeypatch.setenv("HEALDEM_CROWDING", "never")

    def run(vectorised):
        s = periodic_packing(material=material, velocity=0.05, spin=20.0, damping=healdem.BackgroundDamping(),
                             general=general)
        s.threads = threads
        s.engines[2].vectorised = vectorised
        s.engines.insert(3, healdem.HealingEngine(alpha=0.5, tau_d=2e-4, k_sh=5.0))
        s.run(400)
        return snapshot(s) | {"delta_max": s.contact_delta_max.copy(), "healed": s.healed.copy()}

    a, b = run(False), run(True)
    assert_identical(a, b)
    assert np.array_equal(a["delta_max"], b["delta_max"]) and np.array_equal(a["healed"], b["healed"])
    assert a["healed"].any()  # the healing engine read the loop's snapshots and healed


@pytest.mark.parametrize("threads", [1, 2])
def test_the_vectorised_pair_loop_gives_the_one_at_a_time_numbers_with_two_materials(threads, monkeypatch):
    """Two materials in the packing, a third of the particles of the second (stiffer, more
    plastic, more adhesive, less frictional): every lane stages its material pair's constants and
    takes δ* and the plastic slope from them and its radii, the one-at-a-time loop from the pair's
    precomputed arrays; the same numbers to the last bit."""
    monkeypatch.setenv("HEALDEM_CROWDING", "never")

    def run(vectorised):
        s = periodic_packing(velocity=0.05, spin=20.0, damping=healdem.BackgroundDamping())
        s.add_material(healdem.HealMat(k1=3.0, k2=7.5, kt=1.4, kc=2.5, mu=0.4, phi_f=0.08))
        s.material[::3] = 1
        s.threads = threads
        s.engines[2].vectorised = vectorised
        s.run(400)
        return snapshot(s) | {"delta_max": s.contact_delta_max.copy(), "xi": s.contact_xi.copy()}

    a, b = run(False), run(True)
    assert_identical(a, b)
    assert np.array_equal(a["delta_max"], b["delta_max"]) and np.array_equal(a["xi"], b["xi"])
    assert (a["delta_max"] > 0).sum() > 1000  # the contacts were loaded


@pytest.mark.parametrize("threads", [1, 2])
def test_the_vectorised_wall_contacts_give_the_numbers_of_the_one_at_a_time_loop(threads, monkeypatch):
    """Six pressure walls driven onto a moving packing, adhesive (kc_wall = 20 k2) and frictional:
    the wall contacts a vector register at a time (InteractionLoop.vectorised) give the numbers of
    one at a time, to the last bit, on 1 and 2 threads."""
    monkeypatch.setenv("HEALDEM_CROWDING", "never")

    def run(vectorised):
        s = lattice_in_box(5, gap=0.05, velocity=0.02)
        for w in s.walls:
            w.kc, w.mu = 100.0, 0.5
            w.set_pressure(healdem.Schedule.cosine_ramp(0.0, 2.0, 0.0, 0.01))
        s.engines = engines(damping=healdem.BackgroundDamping())
        s.engines[2].vectorised = vectorised
        s.threads = threads
        s.run(4000)
        return snapshot(s) | {"torque": s.torque.copy(), "walls": [(w.position, w.load, w.contacts) for w in s.walls]}

    a, b = run(False), run(True)
    assert_identical(a, b)
    assert np.array_equal(a["torque"], b["torque"]) and a["walls"] == b["walls"]
    assert all(contacts > 0 for _, _, contacts in a["walls"])  # every wall touches the packing
    assert np.abs(a["torque"]).max() > 0  # the walls' friction turned particles
