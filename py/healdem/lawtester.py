"""Two-particle law tester: the production contact law driven along prescribed paths.

The C++ ``LawTester`` runs the real Ig2 -> Ip2 -> Law2 chain (and, for free collisions, the real
leapfrog integrator); this module adds the paths people usually want: an overlap history with an
optional tangential displacement, and head-on collisions reporting the restitution coefficient.
Units: mm, mg, µs.
"""
from __future__ import annotations

import numpy as np

from . import _healdem

__all__ = ["LawTester"]


class LawTester(_healdem.LawTester):
    """Sphere *i* against sphere *j* or a :class:`healdem.Wall`.

    ``LawTester(mat_i, mat_j, radius_i=0.005, radius_j=0.005, dt=5e-6)`` or
    ``LawTester(mat_i, wall, radius_i=0.005, dt=5e-6)``.
    Results are dicts of numpy arrays, one row per step (see :meth:`frame` for a DataFrame).
    """

    def normal_axis(self) -> np.ndarray:
        """Unit normal n of the paths built by :meth:`drive_overlap` (from j to i)."""
        return np.asarray(self.wall.inward_normal) if self.has_wall else np.array([0.0, 0.0, 1.0])

    def _tangent_axes(self) -> np.ndarray:
        axis = self.wall.axis if self.has_wall else 2
        return np.eye(3)[[a for a in range(3) if a != axis]]

    def drive_overlap(self, delta, tangential=None) -> dict:
        """Drive the contact through overlaps ``delta`` (N,) [mm] at a fixed normal.

        ``tangential``: relative tangential surface displacement of i against j [mm], (N,2) in
        the tangent plane's two axes or (N,3) with no normal component, counted from zero before
        the first step. It is imposed by spinning sphere i (about an axis in the tangent plane),
        so the centres, and with them δ and n, follow the normal path exactly.
        """
        delta = np.asarray(delta, dtype=float)
        if delta.ndim != 1 or delta.size == 0:
            raise ValueError(f"delta: got shape {delta.shape}, need (N,) with N >= 1")
        if not np.all(np.isfinite(delta)):
            k = int(np.flatnonzero(~np.isfinite(delta))[0])
            raise ValueError(f"delta[{k}] = {delta[k]} is invalid: must be a finite number")
        n = self.normal_axis()
        radius_i = self.radius_i
        # δ must leave the centres apart (a sphere's centre in front of the wall).
        reach = radius_i if self.has_wall else radius_i + self.radius_j
        if np.any(delta >= reach):
            k = int(np.flatnonzero(delta >= reach)[0])
            raise ValueError(f"delta[{k}] = {delta[k]} is invalid: must be < {reach} "
                             f"({'the radius' if self.has_wall else 'the sum of the radii'})")
        if self.has_wall:
            # The wall moves with its own velocity during the path: follow it.
            plane = self.wall.position + self.wall.velocity * self.dt * np.arange(delta.size)
            rel_pos = np.zeros((delta.size, 3))
            rel_pos[:, self.wall.axis] = plane
            rel_pos += np.outer(radius_i - delta, n)
        else:
            rel_pos = np.outer(radius_i + self.radius_j - delta, n)
        omega_i = None
        if tangential is not None:
            u = np.asarray(tangential, dtype=float)
            if u.ndim != 2 or u.shape[0] != delta.size or u.shape[1] not in (2, 3):
                raise ValueError(f"tangential: got shape {u.shape}, need ({delta.size}, 2) or ({delta.size}, 3)")
            if u.shape[1] == 2:
                u = u @ self._tangent_axes()
            normal_part = np.abs(u @ n)
            if np.any(normal_part > 1e-12 * (1 + np.abs(u).max())):
                raise ValueError("tangential: has a component along the normal; give it in the tangent plane")
            du = np.diff(u, axis=0, prepend=np.zeros((1, 3)))
            arm = radius_i - delta / 2  # a'_i
            # a'_i n × ω_i = du/dt for du ⊥ n  <=>  ω_i = (du × n) / (dt a'_i)
            omega_i = np.cross(du, n) / (self.dt * arm[:, None])
        return self.drive(rel_pos, omega_i=omega_i)

    def restitution(self, speed: float, gap: float = 0.0, max_steps: int = 1_000_000) -> tuple[float, dict]:
        """Head-on collision at approach speed ``speed`` [mm/µs] along the normal.

        Returns (e, record), e = -v_n(after) / v_n(before) of the relative velocity of the
        centres (against a wall: relative to the wall), 0 if the bodies did not separate within
        ``max_steps`` (they stay bound by adhesion).
        """
        if not (np.isfinite(speed) and speed > 0):
            raise ValueError(f"speed = {speed} is invalid: must be a finite number > 0")
        n = self.normal_axis()
        record = self.collide(-speed * n, gap=gap, max_steps=max_steps)
        separated = bool(record["delta"][-1] <= 0 and np.any(record["delta"] > 0))
        e = float(np.dot(self.relative_velocity, n) / speed) if separated else 0.0
        return e, record

    @staticmethod
    def frame(record: dict):
        """The record as a pandas DataFrame; (N,3) columns become name_x, name_y, name_z."""
        import pandas as pd

        columns = {}
        for name, values in record.items():
            if values.ndim == 2:
                for c, axis in enumerate("xyz"):
                    columns[f"{name}_{axis}"] = values[:, c]
            else:
                columns[name] = values
        return pd.DataFrame(columns)
