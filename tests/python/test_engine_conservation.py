"""Conservation laws of the many-particle engine, checked with quantities computed here from
positions and velocities (not by the engine)."""
import numpy as np
import pytest

import healdem
from scenes import periodic_packing


def pair_overlaps(scene):
    """δ of every candidate pair by the minimum image, from the positions alone."""
    pairs = scene.contact_pairs
    r = scene.pos[pairs[:, 0]] - scene.pos[pairs[:, 1]]
    box = np.asarray(scene.cell_size)
    r -= box * np.round(r / box)
    return scene.radius[pairs[:, 0]] + scene.radius[pairs[:, 1]] - np.linalg.norm(r, axis=1), pairs


def energy_series(dt, steps):
    """Undamped, frictionless, non-adhesive packing whose contacts all sit on the reversible
    k2 branch (φf = 1e-6 puts δ* far below every overlap, so the first touch already loads past
    δ*), perturbed by small random velocities. E = Σ ½ m v² + Σ ½ k2 (δ - δf)² with leapfrog
    velocities averaged to whole steps. Contacts that open or close change E only by O(k2 δf²)
    (1e-16 J against 1e-10 J of kinetic energy), so they may."""
    mat = healdem.HealMat(kc=0.0, mu=0.0, kt=0.0, gamma_n=0.0, gamma_t=0.0, phi_f=1e-6)
    s = periodic_packing(mat, velocity=2e-4, adopt=True)
    s.dt = dt
    s.run(1)
    m, k2 = s.mass, mat.k2
    energies = []
    for _ in range(steps):
        v_before = s.vel.copy()
        delta, pairs = pair_overlaps(s)
        a12 = 2 * s.radius[pairs[:, 0]] * s.radius[pairs[:, 1]] / (s.radius[pairs[:, 0]] + s.radius[pairs[:, 1]])
        stretch = np.maximum(delta - 1e-6 * a12, 0)
        s.run(1)
        v = 0.5 * (v_before + s.vel)
        energies.append(0.5 * np.sum(m * np.sum(v**2, axis=1)) + 0.5 * k2 * np.sum(stretch**2))
    return np.array(energies)


def test_energy_is_conserved_to_second_order():
    steps = 400
    e1 = energy_series(5e-6, steps)
    e2 = energy_series(2.5e-6, 2 * steps)
    err1 = np.abs(e1 - e1[0]).max() / e1[0]
    err2 = np.abs(e2 - e2[0]).max() / e2[0]
    print(f"relative energy error: {err1:.3e} at dt, {err2:.3e} at dt/2")
    assert err1 < 1e-3
    assert 3.0 < err1 / err2 < 5.0, f"error ratio {err1 / err2:.2f} for dt -> dt/2, leapfrog gives 4"


@pytest.mark.parametrize("threads", [1, 2])
def test_momentum_is_conserved_without_walls(threads):
    """All contact physics on (adhesion, friction, both dashpots), no background damping:
    Σ m v is conserved to rounding."""
    s = periodic_packing(velocity=0.05, spin=20.0)
    s.threads = threads
    p0 = (s.mass[:, None] * s.vel).sum(axis=0)
    scale = (s.mass[:, None] * np.abs(s.vel)).sum()
    s.run(2000)
    assert s.active_effects()["friction"] and s.active_effects()["adhesion"]
    p1 = (s.mass[:, None] * s.vel).sum(axis=0)
    np.testing.assert_allclose(p1, p0, rtol=0, atol=1e-13 * scale)


def test_free_cluster_conserves_angular_momentum():
    """No walls, no cell: Σ m x × v + I ω is conserved by the pair forces and torques."""
    rng = np.random.default_rng(7)
    n = 64
    pos = np.array(np.meshgrid(*[np.arange(4) * 0.0098] * 3, indexing="ij")).reshape(3, -1).T
    s = healdem.Scene()
    s.add_material(healdem.HealMat())
    s.add_spheres(pos, np.full(n, 0.005), velocities=0.3 * rng.standard_normal((n, 3)))
    s.angvel[:] = 50 * rng.standard_normal((n, 3))
    s.engines = [healdem.ForceResetter(), healdem.Collider(), healdem.InteractionLoop(), healdem.NewtonIntegrator()]
    inertia = 0.4 * s.mass * s.radius**2

    def angular_momentum():
        return (np.cross(s.pos, s.mass[:, None] * s.vel).sum(axis=0) + (inertia[:, None] * s.angvel).sum(axis=0))

    l0 = angular_momentum()
    scale = np.abs(np.cross(s.pos, s.mass[:, None] * s.vel)).sum()
    s.run(3000)
    assert s.n_contacts > 0
    np.testing.assert_allclose(angular_momentum(), l0, rtol=0, atol=1e-12 * scale)
