"""The Python face of the law tester: numpy in and out, paths, live kc, errors that name values."""
import math

import numpy as np
import pytest

import healdem

A = 0.005
DELTA_STAR = 2 * 0.05 * A  # k2/(k2-k1) φf a12 for the paper's material and equal radii


def test_record_is_numpy_arrays_one_row_per_step():
    t = healdem.LawTester(healdem.HealMat(), healdem.HealMat())
    delta = np.linspace(0, 0.5 * DELTA_STAR, 50)
    rec = t.drive_overlap(delta)
    for name in ["t", "delta", "delta_dot", "f_hys", "fn", "delta_max", "branch", "slip"]:
        assert rec[name].shape == (50,), name
    for name in ["normal", "ft", "xi", "rel_pos", "rel_vel"]:
        assert rec[name].shape == (50, 3), name
    np.testing.assert_allclose(rec["delta"], delta, atol=1e-15)
    np.testing.assert_allclose(rec["t"], np.arange(50) * t.dt)
    frame = healdem.LawTester.frame(rec)
    assert {"fn", "ft_x", "xi_z", "branch"} <= set(frame.columns) and len(frame) == 50


def test_tangential_path_sticks_then_slips_at_the_shifted_limit():
    """Hold δ = 0.4 δ* on virgin loading and shear: f_t = -kt u until μ (f_n + kc δ)."""
    mat = healdem.HealMat(gamma_n=0.0, gamma_t=0.0)
    t = healdem.LawTester(mat, mat)
    n = 400
    delta = np.full(n, 0.4 * DELTA_STAR)
    u = np.zeros((n, 2))
    u[:, 0] = np.linspace(0, 1e-3, n)
    rec = t.drive_overlap(delta, tangential=u)
    fn = mat.k1 * 0.4 * DELTA_STAR
    limit = mat.mu * (fn + mat.kc * 0.4 * DELTA_STAR)
    stick = ~rec["slip"]
    assert stick[:10].all() and rec["slip"][-10:].all()
    np.testing.assert_allclose(rec["ft"][stick, 0], -mat.kt * u[stick, 0], rtol=1e-12, atol=1e-18)
    np.testing.assert_allclose(np.linalg.norm(rec["ft"][~stick], axis=1), limit, rtol=1e-12)
    np.testing.assert_allclose(rec["fn"], fn, rtol=1e-12)  # spinning leaves δ and n alone
    np.testing.assert_allclose(rec["normal"], np.tile([0, 0, 1.0], (n, 1)), atol=1e-15)


def test_rigid_rotation_of_the_pair_keeps_the_spring_length():
    """Orbit i around j with both spinning at the orbit rate: v_t = 0, ξ turns with n."""
    mat = healdem.HealMat(gamma_n=0.0, gamma_t=0.0)
    t = healdem.LawTester(mat, mat)
    d = 2 * A - 0.3 * DELTA_STAR
    t.drive_overlap(np.full(5, 0.3 * DELTA_STAR), tangential=np.c_[np.linspace(0, 2e-5, 5), np.zeros(5)])
    length = np.linalg.norm(t.xi)
    rate = 50.0  # rad/µs about y
    steps = np.arange(1, 301)
    angle = rate * t.dt * steps
    rel_pos = d * np.c_[np.sin(angle), np.zeros_like(angle), np.cos(angle)]
    # the backward-difference chord velocity matches a spin of 2 sin(θ/2)/Δt about y
    spin = np.tile([0.0, 2 * math.sin(rate * t.dt / 2) / t.dt, 0.0], (len(steps), 1))
    rec = t.drive(rel_pos, omega_i=spin, omega_j=spin)
    # The chord velocity lags the normal by half a step: a residual slip of O((Ω Δt)²) per step
    # (the exact rotation without it is checked in C++, SpringStaysInTheTangentPlaneWithItsLength).
    np.testing.assert_allclose(np.linalg.norm(rec["xi"], axis=1), length, rtol=1e-6)
    np.testing.assert_allclose(np.einsum("ij,ij->i", rec["xi"], rec["normal"]), 0, atol=1e-12 * length)


def test_live_kc_and_mixing_from_python():
    mat = healdem.HealMat(gamma_n=0.0)
    t = healdem.LawTester(mat, mat)
    t.drive_overlap(np.linspace(0, 0.8 * DELTA_STAR, 200))
    before = t.delta_max
    t.kc_i = 5.0
    assert t.contact_kc == pytest.approx(healdem.harmonic_mean(5.0, 1.0)) == pytest.approx(5 / 3)
    assert t.delta_max == before
    rec = t.drive_overlap(np.linspace(0.8 * DELTA_STAR, 0.02 * DELTA_STAR, 2000))
    assert rec["branch"][-1] == int(healdem.Branch.ADHESIVE)
    assert rec["fn"][-1] == pytest.approx(-5 / 3 * 0.02 * DELTA_STAR, rel=1e-12)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"k1": 6.0}, "k1"),
        ({"k1": float("nan")}, "k1"),
        ({"k2": 2.0}, "k1"),
        ({"kc": -1.0}, "kc"),
        ({"kt": float("inf")}, "kt"),
        ({"mu": -0.5}, "mu"),
        ({"gamma_n": -1.0}, "gamma_n"),
        ({"gamma_t": float("nan")}, "gamma_t"),
        ({"phi_f": 1.0}, "phi_f"),
        ({"density": 0.0}, "density"),
    ],
)
def test_invalid_material_is_refused_by_name(kwargs, name):
    with pytest.raises(ValueError, match=rf"^HealMat\.{name} = .* must be"):
        healdem.HealMat(**kwargs)
    mat = healdem.HealMat()
    key, value = next(iter(kwargs.items()))
    with pytest.raises(ValueError, match=name):
        setattr(mat, key, value)
    assert getattr(mat, key) == getattr(healdem.HealMat(), key)  # left as it was


def test_non_numbers_are_type_errors_naming_the_attribute():
    with pytest.raises(TypeError, match=r"k1 = 'a' is invalid: must be a number"):
        healdem.HealMat(k1="a")


def test_time_step_above_the_stability_bound_is_refused():
    mat = healdem.HealMat()
    with pytest.raises(ValueError, match=r"dt = 0.001 µs is above the stability bound .* µs set by k2"):
        healdem.LawTester(mat, mat, dt=1e-3)
    t = healdem.LawTester(mat, mat, dt=2e-5)  # fine for k2, and a very strong adhesive branch
    t.kc_i = t.kc_j = 1e4                     # (a negative spring over a bounded overlap) is
    rec = t.drive_overlap([1e-5, 2e-5, 1e-5])  # never refused (MODEL.md "Time-step guidance")
    assert rec["fn"][-1] < 0


def test_wall_friction_edit_acts_on_the_existing_contact():
    mat = healdem.HealMat(gamma_n=0.0, gamma_t=0.0)
    t = healdem.LawTester(mat, healdem.Wall(mu=0.0))
    shear = np.c_[np.linspace(0, 3e-4, 50), np.zeros(50)]  # kt u beyond 0.5 k1 δ
    rec = t.drive_overlap(np.full(50, 1e-4), tangential=shear)
    assert np.abs(rec["ft"]).max() == 0
    t.wall.mu = 0.5
    rec = t.drive_overlap(np.full(50, 1e-4), tangential=shear)
    assert np.linalg.norm(rec["ft"][-1]) == pytest.approx(0.5 * mat.k1 * 1e-4, rel=1e-12)


def test_unknown_material_attribute_is_a_type_error():
    with pytest.raises(TypeError, match="'kSH'.*valid: density"):
        healdem.HealMat(kSH=5.0)


def test_invalid_wall_and_tester_input():
    with pytest.raises(ValueError, match=r"Wall.axis = 4"):
        healdem.Wall(axis=4)
    with pytest.raises(ValueError, match=r"Wall z- kc = -1"):
        healdem.Wall(kc=-1.0)
    wall = healdem.Wall()
    with pytest.raises(ValueError, match=r"Wall z- mu = nan"):
        wall.mu = float("nan")
    mat = healdem.HealMat()
    with pytest.raises(ValueError, match=r"dt = -1"):
        healdem.LawTester(mat, mat, dt=-1.0)
    with pytest.raises(ValueError, match=r"radius_i = 0"):
        healdem.LawTester(mat, wall, radius_i=0.0)
    t = healdem.LawTester(mat, mat)
    with pytest.raises(ValueError, match=r"shape \(4, 2\), need \(N, 3\)"):
        t.drive(np.zeros((4, 2)))
    with pytest.raises(ValueError, match=r"delta\[2\] = nan"):
        t.drive_overlap([0.0, 1e-5, float("nan")])
    with pytest.raises(ValueError, match=r"tangential: got shape"):
        t.drive_overlap([0.0, 1e-5], tangential=np.zeros((3, 2)))
    with pytest.raises(ValueError, match=r"delta\[1\] = 0.011 is invalid: must be < 0.01"):
        t.drive_overlap([0.0, 0.011])
    with pytest.raises(ValueError, match=r"delta\[0\] = 0.006 is invalid: must be < 0.005 \(the radius\)"):
        healdem.LawTester(mat, wall).drive_overlap([0.006])
    with pytest.raises(ValueError, match=r"speed = -1"):
        t.restitution(-1.0)
    with pytest.raises(ValueError, match=r"kc_i = -3"):
        t.kc_i = -3.0
