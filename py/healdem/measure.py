"""What a sample is measured by, from a scene's numpy views (units mm, mg, µs; stress 1e9 Pa):
volume fraction, coordination number, kinetic energy, box edges and wall stresses."""
from __future__ import annotations

import numpy as np

WALLS = ("x-", "x+", "y-", "y+", "z-", "z+")


def kinetic_energy(scene) -> float:
    """Translational plus rotational kinetic energy [mg mm²/µs²] (leapfrog half-step velocities)."""
    m, a = scene.mass, scene.radius
    return float(0.5 * np.sum(m * np.sum(scene.vel**2, axis=1))
                 + 0.5 * np.sum(0.4 * m * a**2 * np.sum(scene.angvel**2, axis=1)))


def touching_pairs(scene) -> np.ndarray:
    """(M, 2) the particle-particle pairs in contact after the last step."""
    return scene.contact_pairs[scene.contact_delta_max > 0]


def coordination(scene) -> tuple[float, float, float]:
    """(C, C without rattlers, C with walls): C = 2 × particle-particle contacts / N, every particle
    counted (the Recorder's `coordination`); rattlers are particles with fewer than 4 particle
    contacts (the minimum for a sphere held in 3D without friction), removed with their contacts
    once; C with walls adds each particle-wall contact once: (2 × pp + wall contacts) / N."""
    touching = touching_pairs(scene)
    counts = np.bincount(touching.ravel(), minlength=scene.n)
    n = max(scene.n, 1)
    held = counts >= 4
    kept = touching[held[touching[:, 0]] & held[touching[:, 1]]]
    c_held = 2 * len(kept) / held.sum() if held.any() else 0.0
    walls = sum(w.contacts for w in scene.walls)
    return float(2 * len(touching) / n), float(c_held), float((2 * len(touching) + walls) / n)


def box(scene) -> np.ndarray:
    """Box edges (lx, ly, lz) [mm]: wall to wall (or the periodic cell)."""
    return np.array([scene.box_length(a) for a in range(3)])


def volume_fraction(scene) -> float:
    """ν = Σ (4/3) π a_i³ / (lx ly lz)."""
    return float(np.sum(4 / 3 * np.pi * scene.radius**3) / np.prod(box(scene)))


def wall_stress(scene, *names) -> float:
    """Mean stress of the named walls [1e9 Pa], compressive positive (last step)."""
    return float(np.mean([scene.wall(n).stress for n in names]))


def sample(scene) -> dict:
    """Everything a stage or a record reports about the sample, by name."""
    lx, ly, lz = box(scene)
    c_all, c_held, c_walls = coordination(scene)
    out = {"time": scene.time, "steps": scene.step, "volume_fraction": volume_fraction(scene),
           "coordination": c_all, "coordination_no_rattlers": c_held, "coordination_walls": c_walls,
           "lx": lx, "ly": ly, "lz": lz,
           "kinetic_energy": kinetic_energy(scene), "contacts": scene.n_contacts}
    for name in WALLS:
        if scene.walls:
            out[f"stress_{name}"] = scene.wall(name).stress
    return out


def _mix(a, b):
    """The harmonic mean of two material values, as the contacts mix them (0 if either is 0)."""
    return np.where(a == b, a, np.where((a > 0) & (b > 0), 2 * a * b / np.where(a + b > 0, a + b, 1), 0.0))


def network_time_step(scene, iterations: int = 300, seed: int = 0) -> dict:
    """The leapfrog bound of the scene's contact network as it is now, against the one-contact
    bound of `scene.time_step()`: a particle with several contacts has faster modes than one
    contact on the lightest pair (doc/stability.md). ω_max² is the largest eigenvalue of M⁻¹K,
    K with every touching contact on its stiffest normal branch k2 (and kt in the tangent plane
    where the contact has friction), walls fixed, translations only, undamped; found by power
    iteration (`iterations` sweeps from a seeded random start: the Rayleigh quotient approaches
    ω_max² from below, so dt_network from above). Returns dt_network = 2/ω_max [µs], omega_max
    [1/µs], dt_stable (the one-contact bound) and their ratio."""
    t = scene.contact_forces()
    n = scene.n
    m = np.asarray(scene.mass)
    mats, mat = scene.materials, np.asarray(scene.material)
    field = lambda name: np.array([getattr(x, name) for x in mats])[mat]  # noqa: E731 (per particle)
    k2, kt, mu = field("k2"), field("kt"), field("mu")
    i, j = t["i"].astype(np.int64), t["j"].astype(np.int64)
    wall = j < 0
    jj = np.where(wall, i, j)  # a wall contact: its particle's own values (the wall is fixed)
    kn = np.where(wall, k2[i], _mix(k2[i], k2[jj]))
    wall_mu = np.array([w.mu for w in scene.walls] or [0.0])
    mu_c = np.where(wall, wall_mu[np.where(wall, -1 - j, 0)], np.minimum(mu[i], mu[jj]))
    ks = np.where(mu_c > 0, np.where(wall, kt[i], _mix(kt[i], kt[jj])), 0.0)
    normal = t["normal"]
    inv_sqrt_m = 1 / np.sqrt(m)

    def apply(x):  # M^-1/2 K M^-1/2 x
        u = x * inv_sqrt_m[:, None]
        rel = u[i] - np.where(wall[:, None], 0.0, u[jj])
        along = np.einsum("ij,ij->i", rel, normal)[:, None] * normal
        f = kn[:, None] * along + ks[:, None] * (rel - along)
        out = np.zeros_like(u)
        np.add.at(out, i, f)
        np.add.at(out, j[~wall], -f[~wall])
        return out * inv_sqrt_m[:, None]

    dt_stable = scene.time_step()["dt_stable"]
    if not len(i):
        return {"dt_network": float("inf"), "omega_max": 0.0, "dt_stable": dt_stable, "ratio": float("inf")}
    x = np.random.default_rng(seed).standard_normal((n, 3))
    x /= np.linalg.norm(x)
    lam = 0.0
    for _ in range(iterations):
        y = apply(x)
        lam = float(np.sum(x * y))
        x = y / np.linalg.norm(y)
    omega = float(np.sqrt(lam))
    return {"dt_network": 2 / omega, "omega_max": omega, "dt_stable": dt_stable, "ratio": 2 / omega / dt_stable}
