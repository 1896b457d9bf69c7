"""The healing engine (MODEL.md "Healing") on constructed two- and three-particle states.

The particles are made very heavy (density 1e9 mg/mm³) so that they move as their velocities
say, whatever the contact force: each state is then known in closed form. A contact loaded to
δmax = δ* and unloaded to δ carries Luding's unloading force k2 (δ − δ0), δ0 = (1 − k1/k2) δmax,
floored by the adhesive limit −k'c δ (γn = 0 here: the force is f_hys)."""
import numpy as np
import pytest

import healdem as hd

A = 0.005                 # radius [mm]
DELTA_STAR = 2 * 0.05 * A  # k2/(k2 − k1) φf a12 with the paper's k1 = k2/2, a12 = a
DT = 5e-6
HEAVY = dict(density=1e9, gamma_n=0.0, mu=0.0)


def loaded_chain(n=2, kc=1.0, **mat):
    """n heavy spheres in a row along x, each neighbour pair a contact loaded to δmax = δ*."""
    s = hd.Scene()
    s.log = None
    s.add_material(hd.HealMat(kc=kc, **{**HEAVY, **mat}))
    s.add_spheres([[k * (2 * A - DELTA_STAR), 0, 0] for k in range(n)], [A] * n)
    s.engines = [hd.ForceResetter(), hd.Collider(), hd.InteractionLoop(adopt_overlaps=True), hd.NewtonIntegrator()]
    s.dt = DT
    s.run(1)
    assert np.allclose(s.contact_delta_max[s.contact_delta_max > 0], DELTA_STAR)
    return s


def set_pair(s, overlap, rate):
    """Spheres 0 and 1 at `overlap`, their overlap changing at `rate` (> 0 approaching) [mm/µs]."""
    s.pos[1] = s.pos[0] + [2 * A - overlap, 0, 0]
    s.vel[0], s.vel[1] = [rate / 2, 0, 0], [-rate / 2, 0, 0]


def with_healing(s, **kw):
    h = hd.HealingEngine(**{"tau_d": 0.0, **kw})
    s.engines.insert(3, h)
    return h


def test_tension_and_separating_heals_both_particles():
    s = loaded_chain()
    set_pair(s, 1e-4, -2e-3)  # on the adhesive limit: f_n = −kc δ = −1e-4
    h = with_healing(s, alpha=0.5, k_sh=5.0)
    s.run(1)
    assert list(s.healed) == [1, 1] and list(s.kc) == [5.0, 5.0]
    assert (h.detections, h.events) == (1, 1)
    assert s.healed_fractions() == {"one": 1.0, "two": 1.0, "contacts": 1}


def test_tension_and_approaching_does_not_heal():
    s = loaded_chain()
    set_pair(s, 1e-4, +2e-3)
    h = with_healing(s, alpha=0.5)
    s.run(1)
    assert list(s.healed) == [0, 0] and list(s.kc) == [1.0, 1.0] and h.detections == 0


def test_negative_alpha_heals_compressed_contacts():
    # Just below δ*: compressed, f_n = k2 (δ − δ0) = 5 (4.9e-4 − 2.5e-4) = 1.2e-3 > 0.
    for alpha, heals in ((0.5, False), (-10.0, True)):  # f_n <= −α kc δ = 4.9e-3 holds for α = −10
        s = loaded_chain()
        set_pair(s, 4.9e-4, -2e-3)
        with_healing(s, alpha=alpha)
        s.run(1)
        assert bool(s.healed[0]) == heals, alpha


@pytest.mark.parametrize("alpha, heals", [(0.95, True), (1.05, False), (1.5, False)])
def test_alpha_above_one_never_heals_along_a_quasi_static_unloading(alpha, heals):
    """Without a dashpot f_n >= −k'c δ on every branch, so f_n <= −α k'c δ, α > 1, never holds:
    unloading from δ* to pull-off (and beyond) detects nothing; α < 1 detects on the adhesive limit."""
    s = loaded_chain()
    set_pair(s, DELTA_STAR * 0.999, -1e-3)
    h = with_healing(s, alpha=alpha)
    s.run(int(1.1 * DELTA_STAR / 1e-3 / DT))  # through pull-off
    assert s.n_contacts == 0
    assert (h.detections > 0) == heals and bool(s.healed[0]) == heals


def test_a_healed_particle_is_not_healed_again():
    s = loaded_chain(3)
    s.pos[:] = [[0, 0, 0], [2 * A - 1e-4, 0, 0], [4 * A - 2e-4, 0, 0]]
    s.vel[:] = [[-1e-3, 0, 0], [0, 0, 0], [1e-3, 0, 0]]  # both contacts separating in tension
    h = with_healing(s, alpha=-10.0, k_sh=5.0)  # α < 0: every separating contact is damaged
    s.run(1)
    assert list(s.healed) == [1, 1, 1] and (h.detections, h.events) == (2, 2)  # the middle one once
    s.run(1)  # detected again, nothing left to heal
    assert (h.detections, h.events) == (4, 2) and list(s.kc) == [5.0] * 3


def test_wall_contacts_never_heal():
    s = hd.Scene()
    s.log = None
    s.add_material(hd.HealMat(kc=1.0, **HEAVY))
    s.add_spheres([[A - 1e-4, 0.05, 0.05]], [A], velocities=[[1e-3, 0, 0]])  # leaving the x- wall
    s.set_box([0, 0, 0], [0.1, 0.1, 0.1], kc=5.0)
    h = hd.HealingEngine(alpha=-100.0, tau_d=0.0)
    s.engines = [hd.ForceResetter(), hd.Collider(), hd.InteractionLoop(adopt_overlaps=True), h,
                 hd.WallController(), hd.NewtonIntegrator()]
    s.dt = DT
    s.run(20)
    assert s.wall("x-").contacts == 1 and s.healed[0] == 0 and h.detections == 0


def test_tau_d_is_honoured_in_simulated_time():
    """A contact that stays damaged is detected once per sweep: every ceil(τD/Δt) steps."""
    for tau_d, expected_interval in ((0.0, 1), (10 * DT, 10), (10.5 * DT, 11)):
        s = loaded_chain()
        set_pair(s, 1e-4, -1e-5)  # separating slowly: touching for all 200 steps
        h = with_healing(s, alpha=-10.0, tau_d=tau_d)  # and damaged at every sweep
        assert h.interval(s) == expected_interval
        steps = 200
        s.run(steps)
        assert h.detections == -(-steps // expected_interval), tau_d  # the first step sweeps, then every K


def test_healing_is_a_change_of_kc_and_nothing_else():
    """A sweep that heals particle 0 leaves the step's force and δmax as the law made them; from
    the next step on the contact mixes the new kc (harmonic mean, at once): the run goes on exactly
    as one whose kc was set to kSH by hand after that step, and its pull-off is stronger than
    without healing."""
    RATE = 1e-3

    def unloading(alpha, kc_by_hand=False):
        s = loaded_chain(kc=1.0)
        set_pair(s, 1e-4, -RATE)  # in tension on the adhesive limit, separating
        h = with_healing(s, alpha=alpha, k_sh=5.0, tau_d=1.0)  # one sweep, at the first step
        s.healed[1] = 1  # 1 counts as healed already: only 0 can heal
        s.run(1)
        if kc_by_hand:
            s.kc[0] = 5.0
        return s, h

    # α = 2 never detects along this dashpot-free path: the same kernel, no healing.
    (healed, h), (by_hand, _), (plain, _) = unloading(0.5), unloading(2.0, kc_by_hand=True), unloading(2.0)
    assert h.events == 1 and list(healed.kc) == [5.0, 1.0] and list(plain.kc) == [1.0, 1.0]
    assert np.array_equal(healed.force, plain.force)  # the sweep's step: its force came first
    assert np.array_equal(healed.contact_delta_max, plain.contact_delta_max)
    pulls = {id(s): [] for s in (healed, by_hand, plain)}
    overlaps = []

    def sample(s):
        pulls[id(s)].append(s.force[0, 0])
        if s is healed:  # the overlap at which that force was computed, before the step's move
            overlaps.append(2 * A - (s.pos[1, 0] - s.pos[0, 0]) + RATE * DT)
        return False

    for s in (healed, by_hand, plain):
        s.run(int(1.2e-4 / RATE / DT), until=lambda s=s: sample(s), check_every=1)
    assert pulls[id(healed)] == pulls[id(by_hand)]
    assert np.array_equal(healed.pos, by_hand.pos) and healed.n_contacts == by_hand.n_contacts == 0
    assert max(pulls[id(healed)]) > 1.2 * max(pulls[id(plain)])
    # Never beyond the adhesive limit of the mixed kc, f = k'c δ, and on it at pull-off.
    mixed = 2 * 1.0 * 5.0 / (1.0 + 5.0)
    limit = mixed * np.maximum(overlaps, 0)
    assert np.all(np.array(pulls[id(healed)]) <= limit * (1 + 1e-9) + 1e-18)
    assert np.isclose(pulls[id(healed)], limit, rtol=1e-9).any()


def pull_off_force(kc, preemptive_k_sh=None):
    """The largest attraction along a quasi-static unloading from δmax = δ* (γn = 0)."""
    s = loaded_chain(kc=kc)
    if preemptive_k_sh is not None:
        with_healing(s, preemptive=True, k_sh=preemptive_k_sh)
    set_pair(s, DELTA_STAR * 0.999, -2e-4)
    pulls = []
    s.run(int(DELTA_STAR / 2e-4 / DT), until=lambda: pulls.append(s.force[0, 0]) or False, check_every=1)
    return max(pulls)


def test_healing_intensity_is_the_ratio_of_pull_off_forces():
    """Paper Eq. 6: I_SH = kSH (kc/k2 + 1) / (kc (kSH/k2 + 1)), 3 for kc = 1, kSH = 5, k2 = 5, is the
    ratio of the pull-off forces with kc = kSH and with kc (both from δmax = δ*)."""
    k2, kc, k_sh = 5.0, 1.0, 5.0
    intensity = k_sh * (kc / k2 + 1) / (kc * (k_sh / k2 + 1))
    assert intensity == pytest.approx(3.0)
    ratio = pull_off_force(kc, preemptive_k_sh=k_sh) / pull_off_force(kc)
    assert ratio == pytest.approx(intensity, rel=2e-3)  # sampled every step of 1e-9 mm


def test_preemptive_healing_gives_every_particle_k_sh():
    s = loaded_chain(3)
    h = with_healing(s, preemptive=True, k_sh=7.0)
    s.run(5)
    assert list(s.kc) == [7.0] * 3 and list(s.healed) == [1] * 3 and h.detections == 0


def test_the_healing_engine_belongs_after_the_interaction_loop():
    s = loaded_chain()
    s.engines.insert(2, hd.HealingEngine())
    with pytest.raises(ValueError, match="InteractionLoop must come before HealingEngine"):
        s.run(1)


def test_healing_is_identical_for_any_thread_count_and_across_a_save(tmp_path):
    from scenes import periodic_packing

    def run(threads, split=None):
        s = periodic_packing(material=hd.HealMat(kc=1.0), velocity=0.02, seed=4, adopt=True)
        s.log = None
        s.engines.insert(3, hd.HealingEngine(alpha=0.3, tau_d=20 * 5e-6, k_sh=5.0))
        s.threads = threads
        s.dt = 5e-6
        if split:
            s.run(split)
            s.save(str(tmp_path / "half.hdem"))
            s = hd.Scene.load(str(tmp_path / "half.hdem"))
            s.log = None
        s.run(400 - (split or 0))
        return s

    one = run(1)
    h = one.engines[3]
    assert h.events > 0 and one.healed.sum() > 0
    for other in (run(2), run(3), run(1, split=150)):
        assert np.array_equal(one.kc, other.kc) and np.array_equal(one.pos, other.pos)
        assert (other.engines[3].detections, other.engines[3].events) == (h.detections, h.events)
