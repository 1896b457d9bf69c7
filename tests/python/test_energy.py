"""The energy balance (issue 23 part 1, doc/energy.md): the EnergyTracker's terms close.

Independent expectations: the leapfrog conserves K + ½k x_n x_(n+1) exactly for a linear spring
(so a contact kept on its reversible limit branch closes to rounding); a head-on collision loses
what the analytic restitution coefficient says, K0 (1 − e²), all of it to plasticity (and the
adhesive well); background damping alone takes exactly what K loses. Where a step crosses a
kink of the law the residual is a time-discretisation error: its order as Δt halves is measured.
"""
import math

import numpy as np
import pytest

import healdem as hd
from healdem import compression, tablet
from scenes import engines
from test_restitution import analytic_restitution

A = 0.005  # radius [mm]
DISSIPATION = ("d_dashpot_n", "d_dashpot_t", "d_damping", "d_plastic", "d_friction")
TINY = dict(n=64, seed=3, t_max1=2.0, t_max2=2.0, t0=0.5, tr1=0.7, tr2=0.2, tr3=0.2)


def tracked(mat, dt, x, v=0.0, vy=0.0, offset=0.0, adopt=False, damping=None):
    """Two spheres of radius A, j at (x, offset), approaching along x at v and sliding past each
    other at 2 vy, with an EnergyTracker and a Recorder(energy=True) of every step."""
    s = hd.Scene()
    s.add_material(mat)
    s.add_spheres([[0, 0, 0], [x, offset, 0]], [A, A])
    s.engines = engines(adopt=adopt, damping=damping) + [hd.EnergyTracker(), hd.Recorder(interval=1, energy=True)]
    s.log = None
    s.dt = dt
    s.vel[0] = [v / 2, vy, 0]
    s.vel[1] = [-v / 2, -vy, 0]
    return s


def totals(s):
    return next(e for e in s.engines if isinstance(e, hd.EnergyTracker)).totals()


def residual(s, steps):
    """The largest |energy_residual| over `steps` steps, over the largest kinetic energy."""
    s.run(steps)
    f = s.engines[-1].frame()
    return np.abs(f.energy_residual).max() / (f.ekin_trans + f.ekin_rot).max()


def m12():
    m = 2.0 * 4 / 3 * math.pi * A**3
    return m / 2


def limit_branch(gamma_n):
    """A pair adopted just past δ*, so that it stays on the linear branch k2 (δ − δf)."""
    mat = hd.HealMat(k1=1.5, k2=5.0, kc=50.0, gamma_n=gamma_n, gamma_t=0.0, mu=0.0)
    delta_star = mat.k2 * mat.phi_f * A / (mat.k2 - mat.k1)
    return mat, 2 * A - 1.05 * delta_star


@pytest.mark.parametrize("gamma_n", [0.0, 2e-3])
def test_a_linear_spring_and_its_dashpot_close_to_rounding(gamma_n):
    mat, x = limit_branch(gamma_n)
    s = tracked(mat, 5e-6, x, v=0.001, adopt=True)
    s.run(4000)  # about 4 periods
    f = s.engines[-1].frame()
    scale = np.abs(f.e_elastic).max()
    assert np.abs(f.energy_residual).max() < 1e-10 * scale
    if gamma_n:
        assert f.d_dashpot_n.iloc[-1] > 0.1 * (f.e_reference.iloc[0] - f.e_elastic.min())  # it did dissipate
    else:
        assert (f[list(DISSIPATION)] == 0).all().all()


@pytest.mark.parametrize("kc", [0.0, 1.0, 5.0])
def test_a_collision_loses_what_restitution_says_to_plasticity(kc):
    v0 = 0.02
    mat = hd.HealMat(kc=kc, gamma_n=0.0, gamma_t=0.0, mu=0.0)
    e, _, _ = analytic_restitution(v0, m12(), mat.k1, mat.k2, kc, mat.phi_f * A)
    s = tracked(mat, 1e-6, 2 * A + 1e-5, v=v0)
    s.run(30000)
    t = totals(s)
    k0 = 0.5 * m12() * v0**2
    assert s.n_contacts == 0  # the pair separated
    assert t["ekin_trans"] == pytest.approx(k0 * e**2, rel=1e-3)  # the leapfrog's error at tc/400
    assert t["d_plastic"] == pytest.approx(k0 * (1 - e**2), abs=1e-3 * k0)
    assert abs(t["energy_residual"]) < 1e-5 * k0  # the kinks: contact, the adhesive branch, release


def test_the_residual_at_the_law_s_kinks_falls_as_dt_squared():
    """Contact, δmax growth, the adhesive branch, Coulomb's limit and rotation, all in one oblique
    collision: the residual is a time-discretisation error of order 2."""
    worst = []
    for dt in (1e-5, 5e-6, 2.5e-6, 1.25e-6):  # (without booking the spring an opening contact drops, the
        # residual stopped falling at 7e-6 below 2.5e-6)
        s = tracked(hd.HealMat(kc=0.5), dt, 0.0096, v=0.01, vy=0.003, offset=0.003)
        worst.append(residual(s, int(0.02 / dt)))
        assert totals(s)["d_friction"] > 0 and totals(s)["ekin_rot"] > 0  # it slid and spun
    orders = np.log2(np.array(worst[:-1]) / worst[1:])
    assert (orders > 1.7).all(), (worst, orders)
    assert worst[1] < 1e-4  # at the paper's Δt


def test_background_damping_takes_exactly_what_the_kinetic_energy_loses():
    s = tracked(hd.HealMat(), 5e-6, 0.05, v=0.01, vy=0.003,
                damping=hd.BackgroundDamping(gamma_b=1e-4, gamma_br=1e-4))
    s.angvel[0] = [0, 0, 5.0]
    s.run(2000)
    t = totals(s)
    assert t["d_damping"] > 0.5 * t["e_reference"]
    assert abs(t["energy_residual"]) < 1e-12 * t["e_reference"]


def wall_scene(mode, dt=5e-6):
    """One sphere falling onto the z- wall, which pushes back (motion) or presses with a pressure."""
    s = hd.Scene()
    s.add_material(hd.HealMat(kc=0.5))
    s.add_spheres([[0.02, 0.02, A + 2e-5]], [A], velocities=[[0.001, 0, -0.01]])
    s.set_box([0, 0, 0], [0.04, 0.04, 0.04], mu=0.3, kc=1.0)
    zm = s.wall("z-")
    if mode == "motion":
        zm.set_motion(hd.Schedule.cosine(zm.position, 0.002, 0.05, 0.0))
    else:
        zm.set_pressure(hd.Schedule.constant(1e-3))
    s.engines = engines() + [hd.EnergyTracker(), hd.Recorder(interval=1, energy=True)]
    s.log = None
    s.dt = dt
    return s


@pytest.mark.parametrize("mode", ["motion", "pressure"])
def test_the_walls_work_goes_into_the_balance(mode):
    steps = (2e-5, 1e-5, 5e-6, 2.5e-6, 1.25e-6)
    worst = [residual(wall_scene(mode, dt), int(0.01 / dt)) for dt in steps]
    s = wall_scene(mode)
    s.run(2000)
    assert totals(s)["work_walls"] != 0
    # Order 2 over the four halvings (one halving may gain less: where the kinks fall in a step)
    assert math.log2(worst[0] / worst[-1]) / 4 > 1.7, worst
    assert worst[2] < 1e-4, worst  # at the paper's Δt


@pytest.fixture(scope="module")
def tiny_tablet(tmp_path_factory):
    out = tmp_path_factory.mktemp("tablet")
    tablet.prepare(out, progress=False, **TINY)
    return out


@pytest.mark.parametrize("healing", ["none", "local"])
def test_a_compression_closes_and_healing_shows_as_its_own_term(tiny_tablet, tmp_path, healing):
    series, _ = compression.compress(tiny_tablet, tmp_path / "run", progress=False, tau_cos=8.0, strain=0.05,
                                     healing=healing, energy=True, record_every=200)
    work = series.work_walls.iloc[-1]
    assert work > 0
    assert np.abs(series.energy_residual).max() < 1e-5 * work
    assert series[list(DISSIPATION)].iloc[-1].min() >= 0
    assert (series.e_healing.iloc[-1] != 0) == (healing == "local")


def test_every_stage_of_a_preparation_closes_its_own_balance(tmp_path):
    """prepare(energy=True): each stage's series carries its balance from the stage's start (the
    stage setups change kc, μ and the walls between runs, which no term books)."""
    import pandas as pd

    tablet.prepare(tmp_path / "t", progress=False, **TINY, energy=True)
    for stage in tablet.STAGES:
        f = pd.read_csv(tmp_path / "t" / f"series_{stage.name}.csv")
        scale = max(f.work_walls.abs().max(), f.e_reference.abs().max())
        assert f.energy_residual.abs().max() < 1e-5 * scale, stage.name
    series, _ = compression.compress(tmp_path / "t", tmp_path / "run", progress=False, tau_cos=8.0, strain=0.01)
    assert "energy_residual" not in series  # the tablet's tracker does not follow into a compression without it


def test_tracking_leaves_the_run_bit_identical_on_any_thread_count(tiny_tablet):
    def run(track, threads):
        s = hd.Scene.load(str(tiny_tablet / "tablet.hdem"))
        s.log = None
        s.threads = threads
        xm = s.wall("x-")
        xm.set_motion(hd.Schedule.cosine(xm.position, 0.004, 8.0, s.time))
        if track:
            s.engines.append(hd.EnergyTracker())
        s.run(3000)
        return s

    plain, one, two = run(False, 1), run(True, 1), run(True, 2)
    for name in ("pos", "vel", "angvel"):
        assert np.array_equal(getattr(plain, name), getattr(one, name))
        assert np.array_equal(getattr(one, name), getattr(two, name))
    assert totals(one) == totals(two)


def test_a_run_split_and_saved_midway_accumulates_the_same_totals(tmp_path):
    def scene():
        return tracked(hd.HealMat(kc=0.5), 5e-6, 0.0096, v=0.01, vy=0.003, offset=0.003)

    whole = scene()
    whole.run(3000)
    part = scene()
    part.run(1200)
    part.save(str(tmp_path / "half.hdem"))
    resumed = hd.Scene.load(str(tmp_path / "half.hdem"))
    resumed.log = None
    resumed.run(1800)
    assert totals(resumed) == totals(whole)


def test_the_engine_list_places_the_tracker_after_the_integrator_and_the_recorder_after_it():
    s = tracked(hd.HealMat(), 5e-6, 0.02)
    s.engines = engines() + [hd.Recorder(energy=True)]
    with pytest.raises(ValueError, match="no EnergyTracker"):
        s.run(1)
    s = tracked(hd.HealMat(), 5e-6, 0.02)
    s.engines = engines() + [hd.Recorder(energy=True), hd.EnergyTracker()]
    with pytest.raises(ValueError, match="must come after the EnergyTracker"):
        s.run(1)
    s = tracked(hd.HealMat(), 5e-6, 0.02)
    s.engines = [hd.EnergyTracker()] + engines()
    with pytest.raises(ValueError, match="NewtonIntegrator must come before EnergyTracker"):
        s.run(1)
