"""The stability suite (issue 23, part 2; doc/stability.md): the hard cases at small N.

Every case checks that no position, velocity or force is non-finite and that no particle leaves
the box; where it makes sense the result is compared with an independent expectation (an
analytic solution, a bound of the contact law) and its convergence as Δt halves is measured, as
the observed order p = log2(|e(Δt) − e(Δt/2)| / |e(Δt/2) − e(Δt/4)|). Where a case can close its
energy balance (an EnergyTracker, doc/energy.md) its residual is checked too.
"""
import math
import pathlib

import numpy as np
import pytest

import healdem as hd
from healdem import compression, measure, tablet
from scenes import engines
from test_restitution import analytic_restitution

ROOT = pathlib.Path(__file__).resolve().parents[2]
PAPER_DT = 5e-6  # µs, Herbst & Luding's Δt (tc/100 of their lightest pair)
TINY = dict(n=27, seed=3, t_max1=2.0, t_max2=2.0, t0=0.5, tr1=0.7, tr2=0.2, tr3=0.2)  # test_protocol's SHORT, smaller


def mass(a, rho=2.0):
    return rho * 4 / 3 * math.pi * a**3


def reduced_mass(a_i, a_j):
    return mass(a_i) * mass(a_j) / (mass(a_i) + mass(a_j))


def order(values):
    """Observed orders of a sequence computed at Δt, Δt/2, Δt/4, ... (self-convergence)."""
    d = np.abs(np.diff(np.asarray(values, dtype=float)))
    return np.log2(d[:-1] / d[1:])


def track(s):
    """An EnergyTracker right after the scene's NewtonIntegrator."""
    k = next(i for i, e in enumerate(s.engines) if isinstance(e, hd.NewtonIntegrator))
    s.engines.insert(k + 1, hd.EnergyTracker())


def residual(s):
    """|energy_residual| of the scene's EnergyTracker over the energy that went through it: the
    walls' work, or the reference energy where no wall worked."""
    t = next(e for e in s.engines if isinstance(e, hd.EnergyTracker)).totals()
    return abs(t["energy_residual"]) / max(abs(t["work_walls"]), abs(t["e_reference"]))


def assert_sane(s):
    """No non-finite state, every centre inside the box (when there is one)."""
    for name in ("pos", "vel", "force", "angvel"):
        assert np.isfinite(getattr(s, name)).all(), name
    if s.walls:
        lo = np.array([s.wall(f"{a}-").position for a in "xyz"])
        hi = np.array([s.wall(f"{a}+").position for a in "xyz"])
        assert (s.pos > lo).all() and (s.pos < hi).all(), "a particle left the box"


def pair(mat, dt, v_rel=0.0, a_i=0.005, a_j=0.005, gap=0.0, overlap=None):
    """Two spheres on the x axis, centre of mass at rest, approaching at v_rel (or separating if
    v_rel < 0); `overlap` places them overlapping (adopted: δmax = min(δ, δ*))."""
    s = hd.Scene()
    s.add_material(mat)
    d = a_i + a_j + gap if overlap is None else a_i + a_j - overlap
    s.add_spheres([[0, 0, 0], [d, 0, 0]], [a_i, a_j])
    s.engines = engines(adopt=overlap is not None)
    s.log = None
    s.dt = dt
    m = s.mass.copy()
    s.vel[0] = [v_rel * m[1] / m.sum(), 0, 0]
    s.vel[1] = [-v_rel * m[0] / m.sum(), 0, 0]
    return s


def undamped(**kw):
    return hd.HealMat(**{"gamma_n": 0.0, "gamma_t": 0.0, "mu": 0.0, "kc": 0.0, **kw})


# ---- one contact as a linear spring-dashpot: the limit branch -----------------------------------

def limit_branch_oscillator(dt, gamma, periods=2.0, grid=4e-5, k1=1.5, check=True):
    """Two spheres of radius a0 adopted at δ0 just past δ*, at rest: the contact then stays on the
    reversible limit branch k2(δ − δf) with the dashpot γ (kc = 10 k2 keeps the adhesive limit far
    below), a linear damped oscillator about δf. Returns δ(T) − δf and its analytic value."""
    mat = hd.HealMat(k1=k1, k2=5.0, kc=50.0, gamma_n=gamma, gamma_t=0.0, mu=0.0)
    a = 0.005
    m12 = reduced_mass(a, a)
    delta_f = mat.phi_f * a
    delta_star = mat.k2 * delta_f / (mat.k2 - mat.k1)
    amp = delta_star * (1 + 1e-6) - delta_f
    omega = math.sqrt(mat.k2 / m12)
    zeta = gamma / (2 * math.sqrt(mat.k2 * m12))
    wd = omega * math.sqrt(1 - zeta**2)

    def x(t):
        return amp * math.exp(-zeta * omega * t) * (math.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * math.sin(wd * t))

    def xdot(t):
        return -amp * omega / math.sqrt(1 - zeta**2) * math.exp(-zeta * omega * t) * math.sin(wd * t)

    s = pair(mat, dt, overlap=delta_f + amp)
    # The integrator's velocities live at half steps: start from the exact v(−Δt/2), so that the
    # start costs no order (δ̇ = −(v_j − v_i)).
    v_rel = -xdot(-dt / 2)
    m = s.mass.copy()
    s.vel[0] = [-v_rel * m[1] / m.sum(), 0, 0]
    s.vel[1] = [v_rel * m[0] / m.sum(), 0, 0]
    # The same simulated time for every Δt: `periods` rounded to a multiple of `grid`.
    steps = int(round(round(periods * 2 * math.pi / wd / grid) * grid / dt))
    s.run(steps)
    assert_sane(s)
    delta = 2 * a - (s.pos[1, 0] - s.pos[0, 0])
    if check:
        assert delta_f - amp * 1.001 < delta < delta_star * 1.001  # still on the limit branch
    return delta - delta_f, x(steps * dt), s


def test_limit_branch_without_dashpot_converges_at_second_order_to_the_harmonic_solution():
    dts = [2e-5, 1e-5, 5e-6, 2.5e-6]
    errs, values = [], []
    for dt in dts:
        got, exact, _ = limit_branch_oscillator(dt, gamma=0.0, periods=2.0, grid=2e-5)
        values.append(got)
        errs.append(abs(got - exact))
    p = order(values)
    assert np.all(np.abs(p - 2) < 0.1), p                      # measured 1.93, 1.98
    assert np.all(np.abs(np.log2(np.array(errs[:-1]) / errs[1:]) - 2) < 0.1)
    assert errs[2] < 1e-3 * 0.000107                          # at the paper's Δt: 1e-3 of the amplitude


def test_limit_branch_with_dashpot_decays_as_the_linear_dashpot_at_first_order():
    """ζ = 0.1: the decay over two periods, exp(−2π ζ/√(1−ζ²)) per period, and ω_d = ω √(1−ζ²).
    The dashpot reads the half-step velocity v(t − Δt/2), so the damping term is first order."""
    m12 = reduced_mass(0.005, 0.005)
    gamma = 0.1 * 2 * math.sqrt(5.0 * m12)
    dts = [2e-5, 1e-5, 5e-6, 2.5e-6, 1.25e-6]
    values, errs = [], []
    for dt in dts:
        got, exact, _ = limit_branch_oscillator(dt, gamma=gamma, grid=2e-5)
        values.append(got)
        errs.append(abs(got - exact))
    p = order(values)
    assert np.all((p > 0.9) & (p < 1.3)) and abs(p[-1] - 1) < 0.1, p   # measured 1.19, 1.09, 1.05: towards 1
    assert errs[-1] < 2e-3 * abs(exact)
    assert np.all(np.diff(errs) < 0)


# ---- the documented bound: Δt < 2/ω (√(1+ζ²) − ζ) ---------------------------------------------

@pytest.mark.parametrize("zeta", [0.0, 0.5])
def test_the_bound_is_sharp_for_one_contact_and_above_it_is_refused(zeta):
    """The limit-branch oscillator (k1 = 0.05 k2: δ* − δf = δf/19, a small amplitude) at 0.99 of
    scene.time_step()'s dt_stable stays in contact for 200 periods; at 1.01 it is refused, and
    forced, the unstable mode grows until the contact is torn open (the pair, bound by kc = 10 k2,
    flies apart: ζ = 0) or driven onto its adhesive branch, where the lowered δmax softens it until it
    is stable (ζ = 0.5), or the run reports it: finite, but not the physics (hence the refusal)."""
    m12 = reduced_mass(0.005, 0.005)
    gamma = zeta * 2 * math.sqrt(5.0 * m12)
    omega = math.sqrt(5.0 / m12)
    bound = 2 / omega * (math.sqrt(1 + zeta**2) - zeta)        # the formula, independently
    mat = hd.HealMat(k1=0.25, kc=50.0, gamma_n=gamma, gamma_t=0.0, mu=0.0)
    assert pair(mat, 1e-6, overlap=0.0003).time_step()["dt_stable"] == pytest.approx(bound, rel=1e-12)
    _, _, s = limit_branch_oscillator(0.99 * bound, gamma, periods=200.0, grid=0.99 * bound, k1=0.25, check=False)
    assert_sane(s)
    delta = 0.01 - (s.pos[1, 0] - s.pos[0, 0])
    assert s.n_contacts == 1 and 0 < delta < 2 * mat.phi_f * 0.005
    s = pair(mat, 1.01 * bound, overlap=0.0003)
    with pytest.raises(ValueError, match=r"is above the stability bound .* set by k2, lightest sphere pair"):
        s.run(1)
    s.force_dt = True
    try:
        s.run(2000)
    except hd.UnstableRunError as err:
        assert "is above the stability bound" in str(err) and np.isfinite(s.pos).all()
    else:
        assert_sane(s)
        delta_star = mat.k2 / (mat.k2 - mat.k1) * mat.phi_f * 0.005
        torn = s.n_contacts == 0 and s.vel[1, 0] - s.vel[0, 0] > 0
        # or driven onto the adhesive branch, which lowers δmax until k* is soft enough to be stable
        softened = s.n_contacts == 1 and s.contact_delta_max[0] < 0.99 * delta_star
        assert torn or softened


def chain(n, fraction_of_bound, steps=3000, force=True):
    """n spheres of radius a0 in a line, every contact adopted just past δ* (limit branch, k1 =
    0.05 k2, kc = 10 k2 holds them), at rest, at `fraction_of_bound` of dt_stable. Returns the
    scene and the largest overlap change seen."""
    mat = hd.HealMat(k1=0.25, kc=50.0, mu=0.0, gamma_t=0.0)
    a = 0.005
    delta_star = mat.k2 / (mat.k2 - mat.k1) * mat.phi_f * a
    s = hd.Scene()
    s.add_material(mat)
    s.add_spheres([[k * (2 * a - delta_star * (1 + 1e-6)), 0, 0] for k in range(n)], [a] * n)
    s.engines = engines(adopt=True)
    s.log = None
    s.dt = fraction_of_bound * s.time_step()["dt_stable"]
    s.force_dt = force  # the chain's own bound is under test: past the network check
    s.run(steps)
    assert_sane(s)
    return s


def test_a_chain_is_stable_below_its_own_bound_which_is_lower_than_dt_stable():
    """The fastest mode of a free chain of n equal masses m joined by springs k has
    ω_max = 2 √(k/m) cos(π/(2n)); the pair's (dt_stable's) ω = √(k/m12) = √(2k/m). So leapfrog is
    stable on the chain only below 1/(√2 cos(π/(2n))) of dt_stable (0.718 for n = 8)."""
    n = 8
    ratio = 1 / (math.sqrt(2) * math.cos(math.pi / (2 * n)))
    stable = chain(n, 0.98 * ratio)
    assert stable.n_contacts == n - 1
    torn = chain(n, 1.02 * ratio)
    assert torn.n_contacts < n - 1                               # the alternating mode grew and tore it


def test_a_dt_above_the_network_s_bound_is_refused_at_the_start():
    """dt_stable is the bound of one contact; the chain of 8 is unstable above 0.718 of it (test
    above). The run checks dt against its contact network's own bound (NetworkBound.hpp: the
    undamped translational springs by power iteration) and refuses 0.9 dt_stable; 0.7 runs."""
    with pytest.raises(ValueError, match=r"above the stability bound of the contact network at step 0: .* \(7 "
                                         r"touching contacts; 0.73\d* of the one-contact bound"):
        chain(8, 0.9, force=False)
    assert chain(8, 0.7, force=False).n_contacts == 7


def test_a_network_that_stiffens_past_dt_during_a_run_stops_it_loudly():
    """Eight spheres closing into a chain at 0.9 dt_stable: no contact when the run starts, the
    chain's bound is crossed at the contact list that first holds it (rebuilt every step here)."""
    mat = hd.HealMat(k1=0.25, kc=50.0, mu=0.0, gamma_t=0.0)
    a = 0.005
    s = hd.Scene()
    s.add_material(mat)
    s.add_spheres([[k * (2 * a + 1e-5), 0, 0] for k in range(8)], [a] * 8,
                  velocities=[[-(k - 3.5) * 1e-3, 0, 0] for k in range(8)])
    s.engines = engines(collider=hd.Collider(rebuild_every=1))
    s.log = None
    s.dt = 0.9 * s.time_step()["dt_stable"]
    with pytest.raises(hd.UnstableRunError, match="above the stability bound of the contact network at step"):
        s.run(20_000)
    assert s.step > 10 and s.network_bound()["contacts"] > 0  # stopped when it closed, not at the start
    assert_sane(s)


def test_the_network_bound_is_the_same_by_the_engine_and_by_numpy():
    """Scene.network_bound (C++, what a run checks) against measure.network_time_step (numpy,
    another start vector) on the stored paper-size tablet; Gershgorin's bound lies below both."""
    s, _ = tablet.load_tablet(ROOT / "scripts/data/tablet_1728")
    mine, numpy = s.network_bound(), measure.network_time_step(s)
    assert mine["dt_network"] == pytest.approx(numpy["dt_network"], rel=1e-9)
    assert mine["dt_gershgorin"] < mine["dt_network"]
    assert mine["contacts"] == len(s.contact_forces()["i"])


def test_a_collision_at_the_bound_stays_finite_and_separates():
    mat = hd.HealMat(kc=1.0, mu=0.0)
    s = pair(mat, 1.0, v_rel=0.5, gap=1e-4)
    s.dt = s.time_step()["dt_stable"]
    s.run(200)
    assert_sane(s)
    e = (s.vel[1, 0] - s.vel[0, 0]) / 0.5
    assert s.n_contacts == 0 and 0 < e <= 1


# ---- collisions against the analytic restitution (no viscosity) --------------------------------

CASES = {  # name: material, speed [mm/µs], radii
    "kc=0": (undamped(), 0.5, 0.005, 0.005),
    "kc=1": (undamped(kc=1.0), 0.5, 0.005, 0.005),
    "kc=1e2": (undamped(kc=1e2), 0.5, 0.005, 0.005),
    "kc=1e4": (undamped(kc=1e4), 0.5, 0.005, 0.005),
    "kc=1e6": (undamped(kc=1e6), 0.5, 0.005, 0.005),
    "past delta*": (undamped(kc=1.0), 2.0, 0.005, 0.005),
    "k1=0.99 k2": (undamped(k1=4.95), 0.5, 0.005, 0.005),
    "radii 0.003|0.0075": (undamped(kc=1.0), 0.5, 0.003, 0.0075),
}


def collide(mat, dt, v0, a_i, a_j, phases=4, aligned=False):
    """e = separation over approach speed, averaged over touches at `phases` offsets inside a step
    (aligned: touching at t = 0 exactly)."""
    tc = math.pi * math.sqrt(reduced_mass(a_i, a_j) / mat.k1)
    es = []
    for j in range(phases):
        s = pair(mat, dt, v_rel=v0, a_i=a_i, a_j=a_j, gap=0.0 if aligned else v0 * dt * (j + 0.5) / phases)
        s.run(int(3 * tc / dt) + 1)
        assert_sane(s)
        assert s.n_contacts == 0, "the pair did not separate"
        es.append((s.vel[1, 0] - s.vel[0, 0]) / v0)
    return float(np.mean(es))


@pytest.mark.parametrize("case", list(CASES))
def test_collision_matches_the_analytic_restitution_at_the_paper_s_dt(case):
    """Luding's law without viscosity (doc/model.md "Restitution"; e = √(k1/k*) below δ*, the
    adhesive branch's work k* k'c δ0²/(2(k* + k'c))). Error at Δt = 5e-6 and Δt/4: within 5e-5
    where the adhesive growth time √(m12/k'c) is resolved (≥ 5 steps), within 2e-3 where it is
    not (k'c ≥ 1e4: the pull-off is crossed in a step or two, a first-order error)."""
    mat, v0, a_i, a_j = CASES[case]
    m12 = reduced_mass(a_i, a_j)
    expected, _, _ = analytic_restitution(v0, m12, mat.k1, mat.k2, mat.kc, mat.phi_f * 2 * a_i * a_j / (a_i + a_j))
    resolved = mat.kc == 0 or math.sqrt(m12 / mat.kc) > 5 * PAPER_DT
    for dt in (PAPER_DT, PAPER_DT / 4):
        e = collide(mat, dt, v0, a_i, a_j)
        assert abs(e - expected) < (5e-5 if resolved else 2e-3), (dt, e, expected)


@pytest.mark.parametrize("case", list(CASES))
def test_a_hard_collision_closes_its_energy_balance(case):
    """At the paper's Δt, the residual over K0: the kinks of the law cost O(Δt²) each (measured
    1e-6 to 7e-5); an unresolved adhesive growth time (k'c ≥ 1e4) crosses the pull-off in a step
    or two, a first-order error like the restitution's above (measured 2e-3)."""
    mat, v0, a_i, a_j = CASES[case]
    m12 = reduced_mass(a_i, a_j)
    s = pair(mat, PAPER_DT, v_rel=v0, a_i=a_i, a_j=a_j, gap=0.37 * v0 * PAPER_DT)
    track(s)
    s.run(int(3 * math.pi * math.sqrt(m12 / mat.k1) / PAPER_DT) + 1)
    assert s.n_contacts == 0
    resolved = mat.kc == 0 or math.sqrt(m12 / mat.kc) > 5 * PAPER_DT
    assert residual(s) < (5e-4 if resolved else 5e-3)


def test_a_viscous_collision_converges_at_first_order():
    """γn = 5e-5 (Table 1): the dashpot jumps on at the touch and reads half-step velocities."""
    mat = hd.HealMat(kc=0.0, mu=0.0, gamma_t=0.0)
    dts = [PAPER_DT / 2**k for k in range(4)]
    es = [collide(mat, dt, 0.5, 0.005, 0.005, phases=1, aligned=True) for dt in dts]
    p = order(es)
    assert np.all(np.abs(p - 1) < 0.3), p                      # measured 0.97, 1.01


def test_an_overlap_far_past_delta_star_leaves_at_the_limit_branch_speed():
    """Adopted at δ = 3 δ* at rest (kc = 0): the pair unloads along k2(δ − δf) to δf, then parts;
    ½ m12 v² = ½ k2 (δ − δf)²."""
    mat = undamped()
    a = 0.005
    m12 = reduced_mass(a, a)
    delta_f = mat.phi_f * a
    delta0 = 3 * mat.k2 * delta_f / (mat.k2 - mat.k1)
    expected = (delta0 - delta_f) * math.sqrt(mat.k2 / m12)
    omega = math.sqrt(mat.k2 / m12)
    for dt in (PAPER_DT, PAPER_DT / 4):
        s = pair(mat, dt, overlap=delta0)
        v_half = (delta0 - delta_f) * omega * math.sin(omega * dt / 2)  # exact v_rel(−Δt/2), separating side
        m = s.mass.copy()
        s.vel[0] = [v_half * m[1] / m.sum(), 0, 0]                      # v_rel = v_j − v_i = −v_half (approach)
        s.vel[1] = [-v_half * m[0] / m.sum(), 0, 0]
        s.run(int(2 / omega / dt))
        assert_sane(s)
        assert s.n_contacts == 0
        assert (s.vel[1, 0] - s.vel[0, 0]) == pytest.approx(expected, rel=1e-4)


# ---- tiny tablets: compression, healing, walls --------------------------------------------------

@pytest.fixture(scope="module")
def tiny_tablet(tmp_path_factory):
    out = tmp_path_factory.mktemp("tablet")
    stages = tablet.prepare(out, progress=False, **TINY)
    return out, stages


def compress(folder, dt, tau=8.0, strain=0.01, healing="none", record_dt=2e-5, energy=False, **kw):
    """The protocol's compression (compression.setup) of the tiny tablet up to `strain`, recorded
    every record_dt; returns the axial stress series and the scene."""
    s, p = tablet.load_tablet(folder)
    s.log = None
    params = compression.CompressionParams(tau_cos=tau, healing=healing, dt=dt, energy=energy, **kw)
    ref = compression.setup(s, params, p)
    rec = hd.Recorder(interval=int(round(record_dt / dt)))
    s.engines.append(rec)
    t_end = tau / (2 * math.pi) * math.acos(1 - strain * ref["L0"] / params.a_cos)
    s.run(int(round(round(t_end / record_dt) * record_dt / dt)))
    assert_sane(s)
    t = rec.table()
    return 0.5 * (t["x-_stress"] + t["x+_stress"]), s


def test_the_tiny_preparation_with_kc_wall_20_k2_stays_sane(tiny_tablet):
    """Stage 2 sinters against x walls of kc_wall = 20 k2, stage 3 releases with them pulling."""
    out, stages = tiny_tablet
    s, _ = tablet.load_tablet(out)
    assert_sane(s)
    assert (stages["volume_fraction"] > 0.3).all() and (stages["volume_fraction"] < 0.75).all()


@pytest.mark.parametrize("healing", [dict(), dict(healing="preemptive", k_sh=1e6)],
                         ids=["no healing", "preemptive kSH=1e6"])
def test_fast_compression_converges_at_first_order(tiny_tablet, healing):
    """τcos = 8 µs up to ε = 0.01, the mean axial stress over the run at Δt = 2e-5 ... 2.5e-6:
    order 1 (measured 1.00 both), as the viscous pair above; kSH = 1e6 at these Δt stays sane."""
    means = []
    for dt in (2e-5, 1e-5, 5e-6, 2.5e-6):
        sigma, s = compress(tiny_tablet[0], dt, **healing)
        assert (sigma.max() > 0) and np.isfinite(sigma).all()
        means.append(sigma.mean())
    p = order(means)
    assert np.all(np.abs(p - 1) < 0.2), p
    assert abs(means[2] - means[3]) < 1e-3 * means[3]          # the paper's Δt: within 0.1 % of Δt/2


def test_alpha_below_zero_heals_nearly_every_contact_at_the_first_sweep(tiny_tablet):
    """α = −1: f_n ≤ k'c δ holds for nearly every separating contact, so the first sweep heals them
    all at once (kSH = 1e6, the steepest branch) at the paper's Δt."""
    sigma, s = compress(tiny_tablet[0], PAPER_DT, strain=0.002, healing="local", alpha=-1.0, k_sh=1e6, energy=True)
    h = next(e for e in s.engines if isinstance(e, hd.HealingEngine))
    assert s.healed.mean() > 0.5 and h.events > 0
    assert np.isfinite(sigma).all()
    assert residual(s) < 1e-3, residual(s)


def test_quasi_static_compression_agrees_with_half_the_dt(tiny_tablet):
    """τcos = 320 µs (the paper's quasi-static case) up to ε = 0.002 at the paper's Δt and 2 Δt."""
    a, s = compress(tiny_tablet[0], PAPER_DT, tau=320.0, strain=0.002, record_dt=1e-4)
    b, _ = compress(tiny_tablet[0], 2 * PAPER_DT, tau=320.0, strain=0.002, record_dt=1e-4)
    assert np.allclose(a, b, rtol=0, atol=1e-2 * a.max())        # pointwise (contact events shift a step)
    assert a.mean() == pytest.approx(b.mean(), rel=1e-4)
    work = a.max() * np.prod(measure.box(s)) * 0.002                # ~ σ ε V
    assert measure.kinetic_energy(s) < 1e-3 * work               # quasi-static: no kinetic build-up


def test_adhesive_walls_pulling_a_tablet_apart_stay_bounded(tiny_tablet):
    """kc_wall = 20 k2 on both x walls, pulled outward at 0.02 mm/µs: the walls' tension never
    exceeds the law's pull-off per contact, k'c k2 δf/(k'c + k2) (+ the dashpot), δf = φf 2a."""
    s, p = tablet.load_tablet(tiny_tablet[0])
    s.log = None
    s.dt = PAPER_DT
    track(s)
    for w, v in (("x-", -0.02), ("x+", 0.02)):
        wall = s.wall(w)
        wall.kc = 20 * p["k2"]
        wall.set_motion(hd.Schedule.linear(wall.position, v, s.time))
    mat = s.materials[0]
    kc = 20 * mat.k2
    pull_off = kc * mat.k2 * mat.phi_f * 2 * s.radius.max() / (kc + mat.k2) + mat.gamma_n * 0.1
    worst = 0.0
    for _ in range(20):
        s.run(2000)
        assert_sane(s)
        for w in ("x-", "x+"):
            wall = s.wall(w)
            worst = min(worst, wall.load)
            assert wall.load >= -max(wall.contacts, 1) * pull_off
    assert worst < 0, "the walls never pulled"
    assert residual(s) < 1e-3, residual(s)


def test_pressure_walls_at_ten_times_ps_push_overlaps_far_past_delta_star(tiny_tablet):
    s, p = tablet.load_tablet(tiny_tablet[0])
    s.log = None
    s.dt = PAPER_DT
    for w in s.walls:
        w.set_pressure(hd.Schedule.cosine_ramp(p["p0_ratio"] * p["ps"], 10 * p["ps"], s.time, 0.2))
    track(s)
    s.run(80_000)
    assert_sane(s)
    assert residual(s) < 1e-3, residual(s)
    pairs = s.contact_pairs
    d = np.linalg.norm(s.pos[pairs[:, 0]] - s.pos[pairs[:, 1]], axis=1)
    ai, aj = s.radius[pairs[:, 0]], s.radius[pairs[:, 1]]
    delta = ai + aj - d
    mat = s.materials[0]
    delta_star = mat.k2 / (mat.k2 - mat.k1) * mat.phi_f * 2 * ai * aj / (ai + aj)
    assert (delta / delta_star).max() > 2


def test_radii_at_the_cut_offs_side_by_side_stay_sane():
    """0.003 and 0.0075 mm alternating on a lattice, pressed by six pressure walls at the paper's Δt."""
    s = hd.Scene()
    s.add_material(hd.HealMat(kc=1.0))
    grid = (np.arange(3) + 0.5) * 0.016
    pos = np.array(np.meshgrid(grid, grid, grid, indexing="ij")).reshape(3, -1).T
    radii = np.where(np.arange(len(pos)) % 2 == 0, 0.003, 0.0075)
    s.add_spheres(pos, radii, velocities=0.005 * np.random.default_rng(1).standard_normal(pos.shape))
    s.set_box([0, 0, 0], [0.048] * 3)
    for w in s.walls:
        w.set_pressure(hd.Schedule.cosine_ramp(0.0, 1.0, 0.0, 0.2))
    s.engines = engines(damping=hd.BackgroundDamping())
    s.log = None
    s.dt = PAPER_DT
    s.run(60_000)
    assert_sane(s)
    assert s.n_contacts > 0


# ---- Δt at the bound on a packing ---------------------------------------------------------------

def test_a_packing_forced_above_the_bound_is_reported_never_nan(tiny_tablet):
    s, _ = tablet.load_tablet(tiny_tablet[0])
    s.log = None
    s.dt = 1.5 * s.time_step()["dt_stable"]
    with pytest.raises(ValueError, match="is above the stability bound"):
        s.run(1)
    s.force_dt = True
    try:
        s.run(30_000)
    except hd.UnstableRunError as err:
        assert "is above the stability bound" in str(err)
        assert np.isfinite(s.pos).all()
    else:
        assert_sane(s)


def test_the_network_bound_is_the_chain_s_and_the_pair_s_analytic_one():
    """measure.network_time_step: 2/ω_max of the contact network, by power iteration. A chain of n
    equal spheres on k2 has ω_max = 2 √(k2/m) cos(π/(2n)); a lone pair √(k2/m12), m12 = m/2."""
    ratios = {}
    for n, omega in ((8, lambda k, m: 2 * math.sqrt(k / m) * math.cos(math.pi / 16)),
                     (2, lambda k, m: math.sqrt(2 * k / m))):
        s = chain(n, 0.5, steps=0)
        r = hd.measure.network_time_step(s)
        assert r["dt_network"] == pytest.approx(2 / omega(hd.HealMat().k2, s.mass[0]), rel=1e-9)
        ratios[n] = r["ratio"]
    # The lone pair's undamped bound is a little above dt_stable (which counts its dashpot); the
    # chain's is well below it.
    assert ratios[2] > 1 > 0.75 > ratios[8]
