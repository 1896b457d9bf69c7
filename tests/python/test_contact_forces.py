"""Scene.contact_forces(): every touching contact's force and stored energy, checked against the
engine's own next step (a second method: the InteractionLoop's sums) and against the work the
law returns along a path (the LawTester, integrated numerically)."""
import numpy as np
import pytest

import healdem
from scenes import engines, lattice_in_box, periodic_packing, two_spheres

A = 0.005
DELTA_STAR = 2 * 0.05 * A  # k2/(k2-k1) φf a12 for the paper's material and equal radii


def summed(s, t):
    """Forces and torques on the particles from the table's contacts (walls: j < 0)."""
    f = t["fn"][:, None] * t["normal"] + t["ft"]
    nxft = np.cross(t["normal"], t["ft"])
    radius = np.asarray(s.radius)
    force, torque = np.zeros((s.n, 3)), np.zeros((s.n, 3))
    np.add.at(force, t["i"], f)
    np.add.at(torque, t["i"], -(radius[t["i"]] - t["delta"] / 2)[:, None] * nxft)
    pair = t["j"] >= 0
    np.add.at(force, t["j"][pair], -f[pair])
    np.add.at(torque, t["j"][pair], -(radius[t["j"][pair]] - t["delta"][pair] / 2)[:, None] * nxft[pair])
    return force, torque


@pytest.mark.parametrize("case", ["periodic", "walls"])
def test_the_table_holds_the_forces_the_next_step_applies(case):
    if case == "periodic":
        s = periodic_packing(velocity=0.05, spin=20.0)
    else:  # six pressure walls, adhesive and frictional, pushed onto a moving packing
        s = lattice_in_box(5, gap=0.05, velocity=0.02)
        for w in s.walls:
            w.kc, w.mu = 100.0, 0.5
            w.set_pressure(healdem.Schedule.cosine_ramp(0.0, 2.0, 0.0, 0.01))
        s.engines = engines()
    s.log = None
    s.run(2000)
    t = s.contact_forces()
    assert (t["j"] < 0).any() == (case == "walls") and len(t["i"]) > s.n
    s.run(1)  # no damping engine: the step's forces are the contacts' alone
    force, torque = summed(s, t)
    scale = np.abs(s.force).max()
    np.testing.assert_allclose(force, s.force, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(torque, s.torque, rtol=0, atol=1e-12 * np.abs(s.torque).max())
    for w, wall in enumerate(s.walls):  # the wall loads: the normal forces of its contacts
        assert t["fn"][t["j"] == -1 - w].sum() == pytest.approx(wall.load, rel=1e-12)
    assert set(np.unique(t["branch"])) <= {1, 2, 3, 4}


def test_the_table_does_not_change_the_run():
    a, b = periodic_packing(velocity=0.05, spin=20.0), periodic_packing(velocity=0.05, spin=20.0)
    for s in (a, b):
        s.log = None
        s.run(200)
    a.contact_forces()
    a.run(200), b.run(200)
    assert np.array_equal(a.pos, b.pos) and np.array_equal(a.contact_delta_max, b.contact_delta_max)


@pytest.mark.parametrize("kc", [0.0, 1.0, 5.0])
@pytest.mark.parametrize("depth", [0.5, 0.95, 1.6])  # below, near and beyond δ*
def test_the_stored_normal_energy_is_the_work_the_contact_returns_as_it_opens(kc, depth):
    """e_normal at overlap δ1 (loaded from zero: δmax = δ1, or δ* beyond it) against the work of
    the law's force as the LawTester opens the contact slowly from δ1 to zero (trapezoid rule):
    positive without adhesion, less than the work put in (plasticity); with adhesion the
    adhesive branch takes back part of it (negative near the end)."""
    mat = healdem.HealMat(kc=kc, gamma_n=0.0, gamma_t=0.0)
    d1 = depth * DELTA_STAR
    s = two_spheres(2 * A - d1, material=mat, adopt=True)
    s.run(0)
    t = s.contact_forces()
    assert len(t["fn"]) == 1 and t["delta_max"][0] == pytest.approx(min(d1, DELTA_STAR), rel=1e-12)
    tester = healdem.LawTester(mat, mat)
    load = tester.drive_overlap(np.linspace(0, d1, 4000))
    path = np.linspace(d1, 0, 200_001)
    rec = tester.drive_overlap(path)
    returned = -np.trapz(rec["fn"], rec["delta"])  # ∫ f dδ from 0 up to δ1 along the opening path
    assert t["e_normal"][0] == pytest.approx(returned, rel=1e-6, abs=1e-9 * abs(load["fn"][-1]) * d1)
    put_in = np.trapz(load["fn"], load["delta"])
    assert t["e_normal"][0] < put_in  # plastic loss on the way in
    if kc == 0:
        assert t["e_normal"][0] > 0


def test_the_tangential_energy_is_the_spring_s():
    """Without a tangential dashpot the force is the spring's, -kt ξ, sticking or sliding (the
    spring is set back to the sliding force): kt |ξ|²/2 = |ft|²/(2 kt)."""
    s = periodic_packing(material=healdem.HealMat(gamma_t=0.0), velocity=0.05, spin=20.0)
    s.log = None
    s.run(500)
    t = s.contact_forces()
    ft2 = np.einsum("ij,ij->i", t["ft"], t["ft"])
    np.testing.assert_allclose(t["e_tangential"], ft2 / (2 * healdem.HealMat().kt), rtol=1e-9, atol=1e-30)
    assert t["slip"].any() and (~t["slip"]).any()


def test_healed_counts_the_contact_s_healed_particles():
    s = periodic_packing(velocity=0.01)
    s.log = None
    s.run(10)
    s.healed[::3] = 1
    t = s.contact_forces()
    h = np.asarray(s.healed)
    wall = t["j"] < 0
    np.testing.assert_array_equal(t["healed"][~wall], h[t["i"][~wall]] + h[t["j"][~wall]])
    assert set(np.unique(t["healed"])) <= {0, 1, 2} and (t["healed"] == 2).any()
