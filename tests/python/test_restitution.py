"""Free head-on collisions without any viscosity against the analytic energy balance.

Derivation (doc/model.md, "Restitution"): with reduced mass m12 and approach speed v0 the
contact loads on k1 δ (then on k2(δ - δf) past δ*) to the maximal overlap δm where the kinetic
energy ½ m12 v0² is used up, unloads along k*(δ - δ0), and leaves over the adhesive branch.
The energy given back is ½ k* (δm - δ0)² - ½ k* kc δ0² / (k* + kc), so
    e² = [k* (δm - δ0)² - k* kc δ0² / (k* + kc)] / (m12 v0²).
"""
import math

import numpy as np
import pytest

import healdem

A = 0.005  # radius [mm]


def analytic_restitution(v0, m12, k1, k2, kc, delta_f):
    """Normal restitution coefficient of an undamped Luding contact (independent of healdem)."""
    delta_star = k2 * delta_f / (k2 - k1)
    energy = 0.5 * m12 * v0**2
    if energy <= 0.5 * k1 * delta_star**2:
        delta_m = v0 * math.sqrt(m12 / k1)
        k_star = k1 + (k2 - k1) * delta_m / delta_star
        delta_0 = (1 - k1 / k_star) * delta_m
    else:
        extra = energy - 0.5 * k1 * delta_star**2
        delta_m = delta_f + math.sqrt((delta_star - delta_f) ** 2 + 2 * extra / k2)
        k_star, delta_0 = k2, delta_f
    returned = 0.5 * k_star * (delta_m - delta_0) ** 2 - 0.5 * k_star * kc * delta_0**2 / (k_star + kc)
    return math.sqrt(max(returned, 0.0) / energy), delta_m, delta_star  # 0: the pair stays bound


def undamped(kc):
    return healdem.HealMat(kc=kc, gamma_n=0.0, gamma_t=0.0)


def time_step(m12, k2):
    return math.pi * math.sqrt(m12 / k2) / 20000  # t_c / 20000: leapfrog error O(Δt²) ~ 1e-9


@pytest.mark.parametrize("kc", [0.0, 1.0, 5.0])
@pytest.mark.parametrize("speed", [0.2, 0.7, 1.5, 2.5])
def test_sphere_sphere(speed, kc):
    mat = undamped(kc)
    mass = mat.density * 4 / 3 * math.pi * A**3
    m12 = mass / 2
    tester = healdem.LawTester(mat, mat, radius_i=A, radius_j=A, dt=time_step(m12, mat.k2))
    e, record = tester.restitution(speed)
    expected, delta_m, delta_star = analytic_restitution(speed, m12, mat.k1, mat.k2, kc, mat.phi_f * A)
    assert (delta_m > delta_star) == (speed > 1.0), "speeds are chosen on both sides of δ*"
    assert record["delta"].max() == pytest.approx(delta_m, rel=1e-4)
    assert e == pytest.approx(expected, rel=1e-6)
    if kc > 0 and delta_m < delta_star:
        assert (record["branch"] == int(healdem.Branch.ADHESIVE)).any()


@pytest.mark.parametrize("kc_wall", [0.0, 100.0])
@pytest.mark.parametrize("speed", [0.5, 1.2, 2.5])
def test_sphere_wall(speed, kc_wall):
    mat = undamped(0.0)  # non-adhesive particle: the wall's kc acts alone
    wall = healdem.Wall(axis=1, side=1, position=0.05, kc=kc_wall)
    mass = mat.density * 4 / 3 * math.pi * A**3
    tester = healdem.LawTester(mat, wall, radius_i=A, dt=time_step(mass, mat.k2))
    e, _ = tester.restitution(speed)
    expected, _, _ = analytic_restitution(speed, mass, mat.k1, mat.k2, kc_wall, mat.phi_f * 2 * A)
    assert e == pytest.approx(expected, rel=1e-6)


def test_elastic_limit_below_delta_star_is_sqrt_k1_over_kstar():
    """Luding's classic result without adhesion: e = sqrt(k1 / k*(δm))."""
    mat = undamped(0.0)
    m12 = mat.density * 4 / 3 * math.pi * A**3 / 2
    tester = healdem.LawTester(mat, mat, dt=time_step(m12, mat.k2))
    e, _ = tester.restitution(0.5)
    delta_star = mat.k2 / (mat.k2 - mat.k1) * mat.phi_f * A
    delta_m = 0.5 * math.sqrt(m12 / mat.k1)
    k_star = mat.k1 + (mat.k2 - mat.k1) * delta_m / delta_star
    assert e == pytest.approx(math.sqrt(mat.k1 / k_star), rel=1e-6)


def test_strong_adhesion_with_soft_loading_keeps_the_pair_bound_past_delta_star():
    """k1 = k2/5, kc = k2: just past δ* the elastic energy given back, ½ k2 (δm - δf)², is less
    than the adhesive well ½ k2 kc δf²/(k2 + kc): e = 0 (doc/model.md, "Restitution")."""
    mat = healdem.HealMat(k1=1.0, kc=5.0, gamma_n=0.0, gamma_t=0.0)
    m12 = mat.density * 4 / 3 * math.pi * A**3 / 2
    delta_star = mat.k2 / (mat.k2 - mat.k1) * mat.phi_f * A
    v_star = delta_star * math.sqrt(mat.k1 / m12)  # speed that just reaches δ*
    expected, delta_m, _ = analytic_restitution(1.2 * v_star, m12, mat.k1, mat.k2, mat.kc, mat.phi_f * A)
    assert expected == 0.0 and delta_m > delta_star
    tester = healdem.LawTester(mat, mat, dt=time_step(m12, mat.k2))
    e, record = tester.restitution(1.2 * v_star, max_steps=200_000)
    assert e == 0.0
    assert record["delta"][-1] > 0  # still touching after ~10 contact times


def test_restitution_against_a_moving_wall_is_that_of_a_fixed_wall():
    """Galilean invariance: only the velocity relative to the wall counts."""
    mat = undamped(0.0)
    mass = mat.density * 4 / 3 * math.pi * A**3
    results = []
    for velocity in (0.0, 0.3, -0.2):
        wall = healdem.Wall(axis=2, side=-1, velocity=velocity, kc=20.0)
        e, _ = healdem.LawTester(mat, wall, dt=time_step(mass, mat.k2)).restitution(0.8)
        results.append(e)
    expected, _, _ = analytic_restitution(0.8, mass, mat.k1, mat.k2, 20.0, mat.phi_f * 2 * A)
    assert results == pytest.approx([expected] * 3, rel=1e-6)


def test_oblique_frictional_collision_conserves_angular_momentum():
    """Two different spheres, sliding and rolling contact: the torques -a'_i n × f_t and
    -a'_j n × f_t balance the moment of the tangential force about the centre of mass."""
    mi = healdem.HealMat(kc=1.0)
    mj = healdem.HealMat(kc=0.5, kt=2.0, mu=0.4, density=3.0)
    ri, rj = 0.006, 0.004
    tester = healdem.LawTester(mi, mj, radius_i=ri, radius_j=rj, dt=2e-7)
    m_i, m_j = tester.mass_i, tester.mass_j
    reduced = m_i * m_j / (m_i + m_j)
    inertia_i, inertia_j = 0.4 * m_i * ri**2, 0.4 * m_j * rj**2
    v0, w_i0, w_j0 = [0.3, -0.1, -0.6], [0.0, 20.0, 5.0], [-10.0, 0.0, 0.0]

    def angular_momentum():
        return (reduced * np.cross(tester.relative_position, tester.relative_velocity)
                + inertia_i * np.asarray(tester.omega_i) + inertia_j * np.asarray(tester.omega_j))

    record = tester.collide(v0, omega_i=w_i0, omega_j=w_j0, gap=1e-5)
    start = reduced * np.cross(record["rel_pos"][0], v0) + inertia_i * np.array(w_i0) + inertia_j * np.array(w_j0)
    assert record["delta"].max() > 0 and record["delta"][-1] <= 0
    assert np.abs(record["ft"]).max() > 0 and record["slip"].any() and (~record["slip"]).any()
    assert not np.allclose(tester.omega_i, w_i0)  # the spins did change
    np.testing.assert_allclose(angular_momentum(), start, rtol=0, atol=1e-12 * np.abs(start).max())


def test_dashpot_dissipates():
    """With γn > 0 the same collision gives back strictly less energy."""
    m12 = 2 * 4 / 3 * math.pi * A**3 / 2
    dt = time_step(m12, 5.0)
    e_free, _ = healdem.LawTester(undamped(1.0), undamped(1.0), dt=dt).restitution(0.7)
    damped = healdem.HealMat(kc=1.0, gamma_n=5e-5, gamma_t=0.0)
    e_damped, _ = healdem.LawTester(damped, damped, dt=dt).restitution(0.7)
    assert e_damped < e_free - 1e-3
