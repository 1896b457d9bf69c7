"""Free head-on collisions without any viscosity against the analytic energy balance.

Derivation (doc/model.md, "Restitution"): with reduced mass m12 and approach speed v0 the
contact loads on k1 δ (then on k2(δ - δf) past δ*) to the maximal overlap δm where the kinetic
energy ½ m12 v0² is used up, unloads along k*(δ - δ0), and leaves over the adhesive branch.
The energy given back is ½ k* (δm - δ0)² - ½ k* kc δ0² / (k* + kc), so
    e² = [k* (δm - δ0)² - k* kc δ0² / (k* + kc)] / (m12 v0²).
"""
import math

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
    return math.sqrt(returned / energy), delta_m, delta_star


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
    e, record = tester.restitution(0.5)
    delta_star = mat.k2 / (mat.k2 - mat.k1) * mat.phi_f * A
    k_star = mat.k1 + (mat.k2 - mat.k1) * record["delta"].max() / delta_star
    assert e == pytest.approx(math.sqrt(mat.k1 / k_star), rel=1e-4)


def test_dashpot_dissipates():
    """With γn > 0 the same collision gives back strictly less energy."""
    m12 = 2 * 4 / 3 * math.pi * A**3 / 2
    dt = time_step(m12, 5.0)
    e_free, _ = healdem.LawTester(undamped(1.0), undamped(1.0), dt=dt).restitution(0.7)
    damped = healdem.HealMat(kc=1.0, gamma_n=5e-5, gamma_t=0.0)
    e_damped, _ = healdem.LawTester(damped, damped, dt=dt).restitution(0.7)
    assert e_damped < e_free - 1e-3
