"""Bad input fails loudly, naming the value; the effect set is what the scene has; state files
refuse anything but a complete file of their version; the time step is checked."""
import math
import struct

import numpy as np
import pytest

import healdem
from scenes import engines, lattice_in_box, periodic_packing, two_spheres, with_checksum


def test_empty_scene_is_refused():
    s = healdem.Scene()
    s.engines = engines()
    with pytest.raises(ValueError, match="empty scene"):
        s.run(1)


def test_two_interaction_loops_are_refused():
    s = two_spheres(0.0101)
    s.engines = s.engines[:3] + [healdem.InteractionLoop()] + s.engines[3:]
    with pytest.raises(ValueError, match="2 InteractionLoops; a step needs exactly one"):
        s.run(1)


@pytest.mark.parametrize("threads", [1, 2])
def test_running_from_inside_a_run_is_refused(threads):
    s = two_spheres(0.0101)
    s.threads = threads
    with pytest.raises(RuntimeError, match="while the scene is running"):
        s.run(100, until=lambda: s.run(1), check_every=10)
    assert s.step == 10  # the outer run stopped at its first check
    s.run(5)  # and the scene runs again afterwards
    assert s.step == 15


def test_nan_position_is_refused_by_index():
    s = lattice_in_box(2)
    s.engines = engines()
    s.pos[3, 1] = np.nan
    with pytest.raises(ValueError, match=r"pos\[3\]\[1\] = nan mm is invalid"):
        s.run(1)
    with pytest.raises(ValueError, match=r"positions\[0\]\[2\] = inf"):
        s.add_spheres([[0, 0, np.inf]], [0.005])
    with pytest.raises(ValueError, match=r"radii\[1\] = -0.001 mm is invalid: must be > 0"):
        s.add_spheres([[0, 0, 0.01], [0, 0.01, 0.01]], [0.005, -0.001])


def test_particle_outside_the_walls_is_refused():
    s = lattice_in_box(2)
    s.engines = engines()
    s.pos[0, 0] = -0.001
    with pytest.raises(ValueError, match=r"particle 0 at .* is outside wall x-"):
        s.run(1)


def test_overlap_beyond_delta_star_is_refused_unless_adopted():
    delta_star = 2 * 0.05 * 0.005  # k2/(k2-k1) φf a12
    s = two_spheres(0.010 - 2 * delta_star)
    with pytest.raises(ValueError, match=r"particles 0 and 1 overlap by 0.001 mm > delta\* = 0.0005 mm"):
        s.run(1)
    fine = two_spheres(0.010 - 0.5 * delta_star)
    fine.run(1)
    adopted = two_spheres(0.010 - 2 * delta_star)
    adopted.engines[2].adopt_overlaps = True
    adopted.run(1)
    assert adopted.contact_delta_max[0] == pytest.approx(delta_star)


def test_time_step_above_the_bound_is_refused_then_forced_with_a_warning():
    s = two_spheres(0.0099)
    info = s.time_step()
    m12 = s.mass[0] / 2
    assert info["tc"] == pytest.approx(math.pi * math.sqrt(m12 / 5.0), rel=1e-12)
    assert info["dt_recommended"] == pytest.approx(info["tc"] / 100)
    s.dt = 1.5 * info["dt_stable"]
    with pytest.raises(ValueError, match=r"dt = .* is above the stability bound .* set by k2"):
        s.run(1)
    s.force_dt = True
    s.run(1)
    assert any(m.startswith("WARNING: dt =") for m in s.messages)


def test_strong_wall_adhesion_sets_the_growth_time_not_tc():
    """The paper's sintering stage: kc_wall = 20 k2 on the x walls. The adhesive branch is a
    negative spring over a bounded overlap: it sets a growth time sqrt(m/kc_wall), never tc, the
    bound or the default dt, and a dt that resolves it poorly warns but runs."""
    s = lattice_in_box(2)
    s.engines = engines()
    s.log = None
    s.wall("x-").kc = s.wall("x+").kc = 100.0
    info = s.time_step()
    m1 = s.mass.min()
    m12 = np.sort(s.mass)[:2].prod() / np.sort(s.mass)[:2].sum()
    assert info["tc"] == pytest.approx(math.pi * math.sqrt(m12 / 5.0), rel=1e-12)
    assert info["stiffest"] == "k2, lightest sphere pair"
    assert info["growth_time"] == pytest.approx(math.sqrt(m1 / 100.0), rel=1e-12)
    assert info["steepest"] == "kc_wall (adhesive branch) of wall x-"
    assert info["dt_recommended"] == pytest.approx(info["tc"] / 100, rel=1e-12)
    s.dt = 5e-6                                          # the paper's: runs, no warning
    s.run(1)
    assert not any("WARNING" in m for m in s.messages)
    s.wall("x-").kc = 1e4
    s.run(1)
    assert any("resolves the steepest adhesive branch (kc_wall (adhesive branch) of wall x-" in m
               for m in s.messages), s.messages


def test_the_papers_dt_runs_with_kc_a_million():
    """The paper ran kSH/kc up to 1e6 at dt = 5e-6: the adhesive branch warns, it is not refused."""
    s = lattice_in_box(2, material=healdem.HealMat(kc=1e6))
    s.engines = engines()
    s.log = None
    s.dt = 5e-6
    s.run(10)
    assert any("resolves the steepest adhesive branch" in m for m in s.messages)
    assert s.time_step()["dt_stable"] > 5e-6


def test_a_light_pressure_wall_and_strong_damping_set_the_bound():
    s = lattice_in_box(2)
    s.engines = engines()
    m1 = s.mass.min()
    s.wall("z+").set_pressure(healdem.Schedule.constant(0.1), mass=m1 / 100)
    info = s.time_step()
    m = m1 * (m1 / 100) / (m1 + m1 / 100)
    omega, zeta = math.sqrt(5.0 / m), 5e-5 / (2 * math.sqrt(5.0 * m))
    assert info["stiffest"] == "k2, lightest sphere on wall z+"
    assert info["dt_stable"] == pytest.approx(2 / omega * (math.sqrt(1 + zeta**2) - zeta), rel=1e-12)
    s.wall("z+").fix()
    s.engines = engines(damping=healdem.BackgroundDamping(gamma_b=1.0))
    info = s.time_step()
    assert info["stiffest"] == "background damping gamma_b, lightest sphere"
    assert info["dt_stable"] == pytest.approx(2 * m1 / 1.0, rel=1e-12)


def test_the_default_dt_is_the_recommended_one_fixed_at_the_first_run():
    s = lattice_in_box(2)
    s.engines = engines()
    s.log = None
    recommended = s.time_step()["dt_recommended"]
    assert s.dt == recommended                            # read before any run: the recommendation
    s.run(2)
    assert s.dt == recommended and s.time == 2 * recommended
    assert any(m.startswith("healdem: dt = ") for m in s.messages)
    s.kc[:] = 1e3                                         # later changes do not move it
    s.run(1)
    assert s.dt == recommended
    with pytest.raises(ValueError, match=r"dt = -1 µs is invalid: must be > 0 \(or 0: the recommended dt"):
        s.dt = -1.0


def test_frictionless_non_adhesive_scene_keeps_no_tangential_history_nor_rotation():
    s = periodic_packing(healdem.HealMat(kc=0.0, mu=0.0), velocity=0.05, spin=20.0)
    w0 = s.angvel.copy()
    s.run(200)
    fx = s.active_effects()
    assert not fx["friction"] and not fx["adhesion"] and not fx["rotation"]
    assert fx["normal_viscosity"]
    assert s.engines[2].kernel == "normal-viscosity"
    assert s.contact_xi.shape == (0, 3)
    assert np.array_equal(s.angvel, w0)  # not integrated
    assert "healdem: active effects: normal-viscosity (1 thread)" in s.messages


def test_friction_brings_tangential_history_and_rotation():
    s = periodic_packing(healdem.HealMat(kc=0.0), velocity=0.05)
    s.run(50)
    fx = s.active_effects()
    assert fx["friction"] and fx["rotation"] and not fx["adhesion"]
    assert s.contact_xi.shape == (len(s.contact_pairs), 3)
    assert np.abs(s.contact_xi).max() > 0 and np.abs(s.angvel).max() > 0


def test_wall_adhesion_alone_switches_adhesion_on():
    s = lattice_in_box(2, material=healdem.HealMat(kc=0.0, mu=0.0))
    s.engines = engines()
    s.run(1)
    assert not s.active_effects()["adhesion"]
    s.wall("x+").kc = 100.0
    s.run(1)
    assert s.active_effects()["adhesion"]


@pytest.fixture
def state_file(tmp_path):
    s = periodic_packing(velocity=0.01)
    s.run(20)
    path = tmp_path / "state.hdem"
    s.save(str(path))
    return path


def test_truncated_state_file_is_refused(state_file):
    data = state_file.read_bytes()
    state_file.write_bytes(data[: len(data) // 2])
    with pytest.raises(RuntimeError, match="refused: truncated"):
        healdem.Scene.load(str(state_file))


def test_corrupt_state_file_is_refused(state_file):
    data = bytearray(state_file.read_bytes())
    data[len(data) // 2] ^= 0x01
    state_file.write_bytes(bytes(data))
    with pytest.raises(RuntimeError, match="checksum mismatch"):
        healdem.Scene.load(str(state_file))


def test_state_file_of_another_version_is_refused(state_file):
    data = bytearray(state_file.read_bytes())
    data[8:12] = struct.pack("<I", healdem.STATE_FORMAT_VERSION + 1)
    state_file.write_bytes(bytes(data))
    with pytest.raises(RuntimeError, match=rf"format version {healdem.STATE_FORMAT_VERSION + 1}, this healdem reads versions 1 to "
                       rf"{healdem.STATE_FORMAT_VERSION}"):
        healdem.Scene.load(str(state_file))


def test_other_files_are_refused(tmp_path):
    path = tmp_path / "not-a-state"
    path.write_text("import os\n")
    with pytest.raises(RuntimeError, match="not a healdem state file"):
        healdem.Scene.load(str(path))
    with pytest.raises(RuntimeError, match="cannot write state file"):
        periodic_packing().save(str(tmp_path / "missing-folder" / "x.hdem"))


def test_saved_walls_keep_their_modes(tmp_path):
    s = lattice_in_box(2)
    s.wall("x+").set_pressure(healdem.Schedule.cosine_ramp(0.0, 0.5, 0.0, 1.0), mass=3e-6)
    s.wall("y-").set_motion(healdem.Schedule.table([0.0, 1.0], [0.0, 0.01]))
    s.wall("z-").mu, s.wall("z-").kc = 0.3, 20.0
    s.engines = engines()
    s.run(10)
    path = tmp_path / "walls.hdem"
    s.save(str(path))
    back = healdem.Scene.load(str(path))
    for a, b in zip(s.walls, back.walls):
        assert (a.name, a.mode, a.position, a.velocity, a.mu, a.kc, a.mass) == (b.name, b.mode, b.position,
                                                                                 b.velocity, b.mu, b.kc, b.mass)
    assert back.wall("x+").pressure(0.5) == s.wall("x+").pressure(0.5)
    assert back.wall("y-").motion(0.25) == pytest.approx(0.0025)


def test_state_file_without_the_optional_settled_field_loads(state_file):
    """Files written before `scene.settled` was appended (healdem 0.1.0) still load: the field is
    optional, and without it the configuration counts as placed by hand."""
    data = state_file.read_bytes()
    name = b"scene.settled"
    field = struct.pack("<H", len(name)) + name + struct.pack("<BQ", 2, 1)
    at = data.rfind(field)
    assert at > 0 and at + len(field) + 8 == len(data) - 8, "scene.settled must be the last field"
    body = data[20:at]
    state_file.write_bytes(with_checksum(data[:12] + struct.pack("<Q", len(body)) + body + bytes(8)))
    back = healdem.Scene.load(str(state_file))
    assert back.n == 1728 and back.step == 20
    back.log = None
    back.run(5)


def test_one_engine_object_twice_in_the_list_is_refused():
    s = two_spheres(0.0101)
    r = healdem.Recorder(interval=10)
    s.engines = list(s.engines) + [r, r]  # two Recorders are fine; one Recorder twice records every row twice
    with pytest.raises(ValueError, match=r"the same Recorder is at places \d+ and \d+ of the list; it would act twice"):
        s.run(1)


def test_a_fixed_wall_given_a_velocity_is_refused():
    """A fixed wall does not move: a velocity on it would drive its contacts' dashpots (and the
    relative velocity of their friction) with a motion that never happens."""
    s = lattice_in_box(2)
    s.engines = engines()
    s.wall("x-").velocity = 0.1
    with pytest.raises(ValueError, match=r"wall x-: velocity = 0.1 mm/µs, but the wall is fixed, which does not move"):
        s.run(1)
    s.wall("x-").velocity = 0.0
    s.run(1)


def test_a_damping_alone_sets_a_default_dt_that_resolves_its_decay():
    """Stable up to 2 m/γ, a dashpot alone is resolved only well below m/γ (at m/γ one step stops
    the sphere dead): the default dt is a hundredth of it, and the speed decays as exp(-γ t / m)."""
    s = healdem.Scene()
    s.log = None
    s.add_material(healdem.HealMat(kc=0, mu=0))
    s.add_spheres(np.zeros((1, 3)), [0.005], velocities=np.array([[0.1, 0, 0]]))
    s.engines = [healdem.ForceResetter(), healdem.BackgroundDamping(), healdem.NewtonIntegrator()]
    info = s.time_step()
    tau = s.mass[0] / healdem.BackgroundDamping().gamma_b
    assert info["dt_recommended"] == pytest.approx(tau / 100, rel=1e-12)
    assert "a hundredth of the time constant m/γ of background damping gamma_b" in info["recommended_by"]
    s.run(100)  # one time constant
    assert s.vel[0, 0] == pytest.approx(0.1 * math.exp(-1), rel=0.01)
    assert any("the recommended dt: a hundredth of the time constant" in m for m in s.messages)


def test_a_sphere_needs_an_added_material_and_the_range_says_which():
    with pytest.raises(ValueError, match="the scene has no material yet; call add_material first"):
        healdem.Scene().add_spheres(np.zeros((1, 3)), [0.005])
    s = healdem.Scene()
    s.add_material(healdem.HealMat())
    with pytest.raises(ValueError, match=r"material = 5 is invalid: must be the index of an added material \(0..0\)"):
        s.add_spheres(np.zeros((1, 3)), [0.005], material=5)


def test_state_files_take_path_objects(tmp_path):
    s = two_spheres(0.0101)
    s.save(tmp_path / "s.hdem")
    assert healdem.Scene.load(tmp_path / "s.hdem").n == s.n
    with pytest.raises(TypeError, match="expected str, bytes or os.PathLike object, not int"):
        s.save(3)


def test_a_schedule_says_its_function():
    assert repr(healdem.Schedule.cosine_ramp(0, 0.5, 0, 0.02)) == "Schedule(cosine ramp 0 -> 0.5 over [0, 0.02])"


def test_walls_and_a_periodic_cell_are_refused_at_the_second_call():
    """Either call after the other is refused at once (before, every later run was, with no call
    to undo the first): a scene has a box of walls or a periodic cell."""
    s = healdem.Scene()
    s.set_periodic([0.03] * 3)
    with pytest.raises(ValueError, match=r"set_box: the scene is periodic \(set_periodic\).*make a new Scene"):
        s.set_box([0, 0, 0], [0.03] * 3)
    s = healdem.Scene()
    s.set_box([0, 0, 0], [0.03] * 3)
    with pytest.raises(ValueError, match=r"set_periodic: the scene has walls \(set_box\).*make a new Scene"):
        s.set_periodic([0.03] * 3)
    s.set_box([0, 0, 0], [0.04] * 3)  # a box again replaces the box
