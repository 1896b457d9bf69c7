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
