"""A run means what it says: the engine list is live and checked as a whole, a run stops at the
first unstable state (naming the particle, the step and the likely cause), and nothing a user
does between or inside runs gives a silently wrong result."""
import re

import numpy as np
import pytest

import healdem
from scenes import engines, lattice_in_box, periodic_packing, with_checksum


def box_scene(**kw):
    s = lattice_in_box(3, **kw)
    s.engines = engines()
    s.log = None
    return s


# ---- the engine list ---------------------------------------------------------------------------

def test_engine_list_edits_act_on_the_scene():
    s = box_scene()
    recorder = healdem.Recorder(interval=5)
    s.engines.append(recorder)
    assert len(s.engines) == 6 and s.engines[-1] is recorder
    s.run(20)
    assert len(recorder.table()["t"]) == 4
    del s.engines[-1]
    s.engines += [healdem.Recorder(interval=10)]
    s.engines.insert(0, healdem.Recorder(interval=1))
    assert [e.name for e in s.engines] == ["Recorder", "ForceResetter", "Collider", "InteractionLoop",
                                           "WallController", "NewtonIntegrator", "Recorder"]
    s.engines[0] = healdem.Recorder(interval=2)
    assert s.engines[0].interval == 2
    s.run(10)


def test_something_else_in_the_engine_list_is_refused_at_once():
    s = box_scene()
    with pytest.raises(TypeError, match=r"item 5 is a builtins.object; a healdem scene runs healdem engines"):
        s.engines.append(object())
    assert len(s.engines) == 5


@pytest.mark.parametrize("make, message", [
    (lambda: [], "the list is empty"),
    (lambda: engines()[:-1], "no NewtonIntegrator"),
    (lambda: engines() + [healdem.NewtonIntegrator()], "2 NewtonIntegrators"),
    (lambda: engines()[1:], "no ForceResetter"),
    (lambda: [engines()[1], engines()[2], healdem.ForceResetter()] + engines()[3:],
     "ForceResetter must come before InteractionLoop"),
    (lambda: [healdem.BackgroundDamping()] + engines(), "ForceResetter must come before BackgroundDamping"),
    (lambda: engines() + [healdem.BackgroundDamping()], "BackgroundDamping must come before NewtonIntegrator"),
    (lambda: [healdem.ForceResetter(), healdem.Collider(), healdem.WallController(), healdem.InteractionLoop(),
              healdem.NewtonIntegrator()], "InteractionLoop must come before WallController"),
    (lambda: engines() + [healdem.WallController()], "2 WallControllers"),
])
def test_engine_lists_that_cannot_be_right_are_refused(make, message):
    s = box_scene()
    s.engines = make()
    with pytest.raises(ValueError, match=re.escape(message)):
        s.run(1)
    assert s.step == 0


def test_a_moving_wall_needs_a_wall_controller():
    s = box_scene()
    s.wall("z+").set_pressure(healdem.Schedule.constant(0.1))
    s.engines = [e for e in s.engines if e.name != "WallController"]
    with pytest.raises(ValueError, match="wall z\\+ is pressure-controlled but there is no WallController"):
        s.run(1)


def test_the_engine_list_cannot_change_during_a_run():
    s = box_scene()
    with pytest.raises(RuntimeError, match="scene.engines cannot change during a run"):
        s.run(10, until=lambda: s.engines.append(healdem.Recorder()), check_every=5)
    assert len(s.engines) == 5 and s.step == 5


# ---- a run stops at the first unstable state --------------------------------------------------

@pytest.mark.parametrize("periodic", [False, True])
def test_a_forced_time_step_far_above_the_bound_stops_at_the_first_sign(periodic, tmp_path):
    """force_dt at 20 times the bound: the old engine ran on to all-NaN positions and returned
    normally. Now the run stops at the first step that cannot be trusted: a particle that crossed
    a wall or moved more than half the Verlet skin in one step."""
    s = periodic_packing(velocity=0.01, adopt=True) if periodic else lattice_in_box(3, gap=-0.01)
    if not periodic:
        s.engines = engines(adopt=True)
    s.log = None
    s.dt = 20 * s.time_step()["dt_stable"]
    s.force_dt = True
    with pytest.raises(healdem.UnstableRunError) as err:
        s.run(100_000)
    msg = str(err.value)
    m = re.search(r"at step (\d+) \(t = (\S+) µs\): particle (\d+) (has crossed wall|moved .* in one step)", msg)
    assert m, msg
    step, particle = int(m.group(1)), int(m.group(3))
    assert "is above the stability bound" in msg and "force_dt" in msg
    assert step < 100 and s.step == step and s.time == pytest.approx(float(m.group(2)), rel=1e-5)
    s.save(str(tmp_path / "blown.hdem"))         # left at that step, to be inspected
    back = healdem.Scene.load(str(tmp_path / "blown.hdem"))
    assert back.step == step and (back.pos == s.pos).all()


def test_a_non_finite_position_stops_the_run_at_the_next_step():
    s = lattice_in_box(2, gap=-0.01)
    s.engines = engines(adopt=True)
    s.log = None
    s.dt, s.force_dt = 1e200, True               # the first step throws the particles to infinity
    with pytest.raises(healdem.UnstableRunError, match=r"at step 1 .*: particle 0 has a non-finite position"):
        s.run(10)
    assert s.step == 1 and not np.isfinite(s.pos[0]).all()


@pytest.mark.parametrize("threads", [1, 2])
def test_a_particle_fast_enough_to_tunnel_through_a_wall_is_stopped_before_it_moves(threads):
    """A particle can only cross a wall by moving more than its radius in a step, more than half
    the skin: that is caught first, before the step that would carry it through."""
    s = box_scene()
    s.threads = threads
    right = s.wall("x+").position
    k = int(np.argmax(s.pos[:, 0]))
    s.pos[k, 0] = right - 0.006
    s.vel[k] = [0.012 / s.dt, 0.0, 0.0]          # through the wall within one step
    with pytest.raises(healdem.UnstableRunError, match=rf"at step 0 .* particle {k} moved 0.012 mm in one step, "
                                                      r"more than half the Verlet skin"):
        s.run(100)
    assert s.step == 0 and s.pos[k, 0] == right - 0.006


@pytest.mark.parametrize("threads", [1, 2])
def test_a_wall_driven_through_the_particles_stops_the_run_at_once(threads):
    s = box_scene()
    s.threads = threads
    wall = s.wall("x+")
    k = int(np.argmax(s.pos[:, 0]))
    gap = wall.position - s.pos[k, 0]
    wall.set_motion(healdem.Schedule.linear(wall.position, -2 * gap / s.dt, s.time))
    with pytest.raises(healdem.UnstableRunError, match=r"at step 1 .* has crossed wall x\+"):
        s.run(100)
    assert s.step == 1 and wall.position < s.pos[k, 0]
    with pytest.raises(healdem.UnstableRunError, match=r"at step 1 .* has crossed wall x\+"):
        s.run(1)                                     # the state it left says so again


# ---- no silent wrong results -------------------------------------------------------------------

def test_periodic_contacts_hold_however_far_the_particles_have_drifted():
    """Positions are never wrapped: the image shift of a pair grows with the cells it crossed.
    With 8-bit shifts, the contact of two particles 200 cells apart vanished."""
    def pair(offset_cells):
        s = healdem.Scene()
        s.add_material(healdem.HealMat(kc=0.0, mu=0.0))
        L = 0.05
        x0 = 0.5 * L + offset_cells * L
        s.add_spheres([[x0, 0.02, 0.02], [0.5 * L + 0.0099, 0.02, 0.02]], [0.005, 0.005],
                      velocities=[[0.01, 0, 0], [-0.01, 0, 0]])
        s.set_periodic([L, L, L])
        s.engines = engines()
        s.log = None
        s.run(40)
        return s

    near, far = pair(0), pair(200)
    assert near.n_contacts == 1 and far.n_contacts == 1
    np.testing.assert_allclose(far.force, near.force, rtol=1e-6)
    np.testing.assert_allclose(far.vel, near.vel, rtol=1e-9)


def test_add_spheres_keeps_the_history_of_wall_contacts():
    """A sphere driven into a wall past virgin loading, then a far sphere added: the wall contact
    goes on along its unloading line, as if nothing had been added."""
    def scene(add):
        s = healdem.Scene()
        s.add_material(healdem.HealMat(kc=0.0, mu=0.0, gamma_n=0.0))
        s.add_spheres([[0.0049999, 0.05, 0.05]], [0.005], velocities=[[-0.01, 0, 0]])
        s.set_box([0, 0, 0], [0.1, 0.1, 0.1])
        s.engines = engines()
        s.log = None
        s.dt = 5e-6
        s.run(250)                               # past the deepest overlap: unloading
        assert s.wall("x-").contacts == 1 and s.vel[0, 0] > 0
        if add:
            s.add_spheres([[0.08, 0.08, 0.08]], [0.005])
        s.run(50)
        return s

    kept, added = scene(False), scene(True)
    assert added.wall("x-").contacts == 1 and added.wall("x-").load > 0
    assert added.wall("x-").load == kept.wall("x-").load
    assert added.vel[0, 0] == kept.vel[0, 0]


def test_a_motion_schedule_must_start_where_the_wall_is():
    s = box_scene()
    wall = s.wall("x+")
    wall.set_motion(healdem.Schedule.cosine(0.0, -0.01, 2.0))  # starts at 0, the wall is at L
    with pytest.raises(ValueError, match=r"wall x\+: its motion schedule gives x\(t = 0 µs\) = 0 mm but the wall "
                                         r"stands at .* mm: a schedule must start where the wall is"):
        s.run(1)
    start = wall.position
    wall.set_motion(healdem.Schedule.cosine(start, -0.01, 2.0))
    s.run(100)
    assert wall.position == pytest.approx(start - 0.005 * (1 - np.cos(2 * np.pi * s.time / 2.0)), rel=1e-12)


def split_run(switch, total=400, at=200):
    """The same scene run (a) whole with `switch` applied from the until callback at step `at`,
    (b) in two runs with `switch` applied between them."""
    def scene():
        s = lattice_in_box(3, gap=0.01, velocity=0.05, material=healdem.HealMat(kc=0.0, mu=0.0))
        s.engines = engines()
        s.log = None
        return s

    inside = scene()
    inside.run(total, until=lambda: inside.step == at and switch(inside) and False, check_every=at)
    between = scene()
    between.run(at)
    switch(between)
    between.run(total - at)
    return inside, between


@pytest.mark.parametrize("name, switch", [
    ("adhesion", lambda s: s.kc.__setitem__(slice(None), 1.0) or True),
    ("friction", lambda s: [setattr(w, "mu", 0.5) for w in s.walls] and True),
])
def test_effects_switched_on_inside_a_run_act_from_the_next_step(name, switch):
    inside, between = split_run(switch)
    assert sum(w.contacts for w in between.walls) > 0  # the walls' friction had contacts to act on
    assert name in inside.engines[2].kernel and name in between.engines[2].kernel
    np.testing.assert_array_equal(inside.pos, between.pos)
    np.testing.assert_array_equal(inside.vel, between.vel)
    np.testing.assert_array_equal(inside.contact_delta_max, between.contact_delta_max)


def test_radii_cannot_change_during_a_run():
    s = box_scene()
    with pytest.raises(RuntimeError, match="radii, masses or materials were changed during a run"):
        s.run(20, until=lambda: s.radius.__setitem__(0, 0.006), check_every=10)


@pytest.mark.parametrize("call", [
    lambda s: s.add_spheres([[0.03, 0.03, 0.03]], [0.001]),
    lambda s: s.set_box([0, 0, 0], [1, 1, 1]),
    lambda s: s.add_material(healdem.HealMat()),
    lambda s: setattr(s, "threads", 2),
])
def test_structure_cannot_change_during_a_run(call):
    s = box_scene()
    with pytest.raises(RuntimeError, match="during a run"):
        s.run(20, until=lambda: call(s), check_every=10)
    assert s.n == 27 and s.step == 10


# ---- found in a review of the above -------------------------------------------------------------

def test_the_last_step_of_a_run_is_checked_too():
    s = lattice_in_box(2, gap=-0.01)
    s.engines = engines(adopt=True)
    s.log = None
    s.dt, s.force_dt = 1e200, True
    with pytest.raises(healdem.UnstableRunError, match=r"at step 1 .*: particle 0 has a non-finite position"):
        s.run(1)
    with pytest.raises(healdem.UnstableRunError, match=r"at step 1 .*: particle 0 has a non-finite position"):
        s.run(1)                                   # and the next run says the same


def test_the_speed_check_does_not_depend_on_how_a_run_is_split():
    def scene():
        s = healdem.Scene()
        s.add_material(healdem.HealMat(kc=0.0, mu=0.0))
        s.add_spheres([[0.02, 0.05, 0.05], [0.08, 0.05, 0.05]], [0.005, 0.005])
        s.set_periodic([0.1] * 3)
        s.engines = engines()
        s.log = None
        s.dt = 5e-6
        return s

    steps = []
    for pieces in ([12], [2, 10], [1] * 12):
        s = scene()
        skin = s.engines[1].skin or 0.2 * 0.005
        s.vel[0] = [0.3 * skin / s.dt, 0, 0]        # fine: 0.3 skin per step
        for n in pieces:
            s.run(n)
        s.vel[0] = [0.6 * skin / s.dt, 0, 0]        # now 0.6 skin per step: caught at once
        with pytest.raises(healdem.UnstableRunError, match=r"particle 0 moved .* in one step"):
            for n in pieces:
                s.run(n)
        steps.append(s.step)
    assert steps == [12, 12, 12]


def test_recorder_rows_asked_from_python_are_safe():
    s = lattice_in_box(2)
    s.engines = engines()
    s.log = None
    fresh = healdem.Recorder()
    fresh.record(s)                                  # never started: columns made now
    assert len(fresh.table()["t"]) == 1
    p = healdem.Scene()
    p.add_material(healdem.HealMat())
    p.add_spheres([[0.05] * 3], [0.005])
    p.set_periodic([0.1] * 3)
    with pytest.raises(ValueError, match="the scene's walls changed since its columns were made"):
        fresh.record(p)                              # another layout of columns
    r = healdem.Recorder(interval=1)
    s.engines.append(r)
    s.run(10, until=lambda: (s.step == 6 and r.clear()) or False, check_every=2)
    assert list(r.table()["step"]) == [6, 7, 8, 9]   # cleared after step 6: its columns made again


def test_one_engine_serves_one_scene():
    a, b = box_scene(), box_scene()
    a.run(1)
    b.engines = a.engines
    with pytest.raises(ValueError, match=r"this ForceResetter already serves another scene"):
        b.run(1)
    b.engines = engines()
    b.run(1)


def test_state_files_with_impossible_structure_are_refused(tmp_path):
    import struct
    s = box_scene()
    s.run(1)
    path = tmp_path / "s.hdem"
    s.save(str(path))
    data = bytearray(path.read_bytes())
    name = b"wall.axis"
    at = data.find(struct.pack("<H", len(name)) + name) + 2 + len(name) + 9
    data[at:at + 8] = struct.pack("<q", 100000)      # axis of the first wall
    path.write_bytes(with_checksum(data))
    with pytest.raises(RuntimeError, match="wall.axis = 100000 is out of range: must be an integer from 0 to 2"):
        healdem.Scene.load(str(path))


def test_box_length_and_material_indices_are_checked():
    s = box_scene()
    with pytest.raises(ValueError, match=r"axis = 100 is invalid: must be 0, 1 or 2"):
        s.box_length(100)
    s.material[0] = 10**8
    s.time_step()                                    # no out-of-range access
    with pytest.raises(ValueError, match=r"material\[0\] = 100000000 is invalid"):
        s.run(1)


def test_a_skin_set_inside_a_run_acts_safely():
    s = box_scene()
    collider = s.engines[1]
    s.run(10, until=lambda: setattr(collider, "skin", 0.0) or False, check_every=5)
    assert collider.skin > 0 and s.step == 10         # 0 means auto: the skin stays
    p = periodic_packing(velocity=0.0, adopt=True)
    p.log = None
    with pytest.raises(ValueError, match="periodic cell size.* is too small"):
        p.run(10, until=lambda: setattr(p.engines[1], "skin", 0.05) or False, check_every=5)


def test_walls_moved_by_hand_after_a_run_are_checked_like_placed_particles():
    s = box_scene()
    s.run(10)
    for w in s.walls:
        w.position += 0.0025 * w.inward_normal[w.axis]  # 2.5 µm inward: beyond δ* into the outer spheres
    with pytest.raises(ValueError, match=r"overlaps wall .* without contact history"):
        s.run(1)


def test_a_wall_put_in_pressure_mode_inside_a_run_needs_a_wall_controller():
    s = box_scene()
    s.engines = [e for e in engines() if e.name != "WallController"]
    with pytest.raises(ValueError, match=r"wall z\+ is pressure-controlled but there is no WallController"):
        s.run(10, until=lambda: s.wall("z+").set_pressure(healdem.Schedule.constant(0.1)) or False, check_every=5)


def test_positions_too_many_periodic_cells_away_are_refused():
    s = healdem.Scene()
    s.add_material(healdem.HealMat())
    s.add_spheres([[0.05 + 0.1 * 2**30, 0.05, 0.05]], [0.005])
    s.set_periodic([0.1] * 3)
    s.engines = engines()
    with pytest.raises(ValueError, match=r"pos\[0\]\[0\] = .* mm is invalid: must be within 2\^29 periodic cells"):
        s.run(1)
