"""healdem against YADE's Law2_ScGeom_LudingPhys_Basic on the same paths (doc/yade.md).

    /usr/bin/python3 scripts/yade/crosscheck.py --out out/crosscheck [--figures doc/figures] [--small]

Runs healdem here and YADE headless (``yade -n -x scripts/yade/crosscheck_yade.py``, in SI
through healdem.units) on:

* pair ``coincide``: two equal spheres, overlap 0 -> 0.6 -> 0.2 -> 0.6 -> 1.2 -> 0.7 δ*
  (virgin loading, unloading into attraction above the adhesive limit, reloading, the limit
  branch): where YADE's deviations (doc/design/MODEL.md) act only through its one-step lag of k*;
* pair ``adhesive``: 0 -> 0.6 -> 0.1 -> 0.5 -> 0 -> 0.4 δ* (the adhesive branch, reload from it,
  pull-off, a new contact): YADE lowers δmax by a lagged linear formula instead of the exact root;
* pair ``tangential``: loading to 0.6 δ*, sliding at constant overlap, then unloading to the
  adhesive branch at 0.12 δ* while sliding: YADE's Coulomb limit μ|fn| against healdem's
  μ max(0, fn + kc δ): an expected difference of μ kc δ;
* ``packing``: 64 spheres (Gaussian radii, 3 % spread, on a jittered lattice) in a periodic
  cell, deformed affinely (stretch diag(1 - e, 1 - e/2, 1 - e/2), e: 0 -> 0.04 -> 0 -> 0.025),
  frictionless, kinematic (positions imposed every step): every particle's total force.

All viscosities are 0 (YADE's single G0 cannot be γn and γt at once). Writes ``result.npz``
(healdem's and YADE's arrays) and ``summary.json`` (the largest differences) into --out;
--figures: the plots of doc/yade.md. --small: shorter paths (the test suite's size).
Units of the arrays: mm, 1e3 N (healdem's).
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile

import numpy as np

import healdem as hd
from healdem import units
from healdem.io import atomic_path

HERE = pathlib.Path(__file__).resolve().parent
MAT = dict(density=2.0, k1=2.5, k2=5.0, kc=1.0, kt=1.0, mu=0.5, gamma_n=0.0, gamma_t=0.0, phi_f=0.05)
RADIUS = 0.005
DT = 5e-6


def segments(points, h):
    """Piecewise linear path through ``points`` [mm] with steps of about ``h`` [mm] (first point excluded)."""
    out = []
    for a, b in zip(points[:-1], points[1:]):
        n = max(1, int(round(abs(b - a) / h)))
        out.append(np.linspace(a, b, n + 1)[1:])
    return np.concatenate(out)


def pair_paths(resolution):
    """{name: (delta (N,) [mm], tangential displacement (N,) [mm])}; ``resolution``: steps per δ*."""
    t = hd.LawTester(hd.HealMat(**MAT), hd.HealMat(**MAT), RADIUS, RADIUS, DT)
    ds = t.phys.delta_star
    h = ds / resolution
    coincide = segments(np.array([0.0, 0.6, 0.2, 0.6, 1.2, 0.7]) * ds, h)
    adhesive = segments(np.array([0.0, 0.6, 0.1, 0.5, 0.0]) * ds, h)
    adhesive = np.concatenate([adhesive, segments(np.array([0.0, 0.4]) * ds, h)])
    load = segments(np.array([0.0, 0.6]) * ds, h)
    slide = np.full(resolution, 0.6 * ds)
    unload = segments(np.array([0.6, 0.12]) * ds, h)
    hold = np.full(resolution, 0.12 * ds)
    tangential = np.concatenate([load, slide, unload, hold])
    u = np.concatenate([np.zeros(len(load)), np.linspace(0, 1.2e-3, len(slide) + 1)[1:]])
    u = np.concatenate([u, u[-1] + 1.2e-3 / len(slide) * np.arange(1, len(unload) + len(hold) + 1)])
    return {"coincide": (coincide, np.zeros_like(coincide)), "adhesive": (adhesive, np.zeros_like(adhesive)),
            "tangential": (tangential, u)}, ds


def healdem_pair(delta, u):
    t = hd.LawTester(hd.HealMat(**MAT), hd.HealMat(**MAT), RADIUS, RADIUS, DT)
    rec = t.drive_overlap(delta, tangential=np.c_[u, np.zeros_like(u)] if np.any(u) else None)
    touching = delta > 0
    return np.where(touching, rec["fn"], 0.0), np.where(touching, np.linalg.norm(rec["ft"], axis=1), 0.0)


def packing_setup(n_side=4, seed=7):
    rng = np.random.default_rng(seed)
    spacing = 0.0102
    g = (np.arange(n_side) + 0.5) * spacing
    X = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T + rng.normal(0, 1e-4, (n_side**3, 3))
    r = np.clip(rng.normal(RADIUS, 0.03 * RADIUS, n_side**3), 0.9 * RADIUS, 1.1 * RADIUS)
    return X, r, np.full(3, n_side * spacing)


def packing_path(small):
    h = 4e-5 if small else 2e-5
    e = segments(np.array([0.0, 0.04, 0.0, 0.025]), h)
    return np.c_[1 - e, 1 - 0.5 * e, 1 - 0.5 * e], e


def healdem_packing(X, r, L, stretch):
    s = hd.Scene()
    s.add_material(hd.HealMat(**{**MAT, "mu": 0.0, "kt": 0.0}))
    s.add_spheres(X, r)
    s.set_periodic(L.tolist())
    s.engines = [hd.ForceResetter(), hd.Collider(), hd.InteractionLoop(), hd.NewtonIntegrator()]
    s.dt = DT
    s.log = None
    out = np.empty((len(stretch), len(r), 3))
    for k, st in enumerate(stretch):
        s.set_periodic((st * L).tolist())
        s.pos[:] = st * X
        s.vel[:] = 0.0
        s.angvel[:] = 0.0
        s.run(1)
        out[k] = s.force
    return out


def yade_mat(mat):
    k = lambda v: units.to_si(v, "stiffness")  # noqa: E731
    return {"k1": k(mat["k1"]), "kp": k(mat["k2"]), "kc": k(mat["kc"]), "ks": k(mat["kt"]), "PhiF": mat["phi_f"],
            "mu": mat["mu"], "density": units.to_si(mat["density"], "density")}


def run_yade(spec, workdir):
    inp, out = pathlib.Path(workdir) / "in.json", pathlib.Path(workdir) / "out.npz"
    inp.write_text(json.dumps(spec))
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
    r = subprocess.run([shutil.which("yade") or "yade", "-n", "-x", str(HERE / "crosscheck_yade.py"), str(inp), str(out)],
                       capture_output=True, text=True, env=env, cwd=workdir, timeout=1200)
    if r.returncode != 0 or "CROSSCHECK_YADE_DONE" not in r.stdout:
        raise RuntimeError(f"the YADE half failed ({r.returncode}):\n{r.stdout[-2000:]}\n{r.stderr[-2000:]}")
    with np.load(out) as z:
        return {k: z[k] for k in z.files}


def crosscheck(small=False):
    """Both codes on every path; returns (arrays, summary)."""
    paths, ds = pair_paths(500 if small else 2000)
    L_si = lambda v: units.to_si(np.asarray(v), "length")  # noqa: E731
    spec = {"pairs": {}}
    arrays = {"delta_star": ds}
    for name, (delta, u) in paths.items():
        fn, ft = healdem_pair(delta, u)
        arrays.update({f"{name}_delta": delta, f"{name}_u": u, f"{name}_fn_healdem": fn, f"{name}_ft_healdem": ft})
        du = np.diff(u, prepend=0.0)
        omega = units.to_si(du / (DT * (RADIUS - delta / 2)), "angular_velocity")  # surface speed a' ω = du/dt
        spec["pairs"][name] = {"mat": yade_mat(MAT), "radius": [L_si(RADIUS).item()] * 2, "dt": units.to_si(DT, "time"),
                               "delta": L_si(delta).tolist(), "omega": omega.tolist()}
    X, r, L = packing_setup()
    stretch, e = packing_path(small)
    arrays.update(packing_strain=e, packing_force_healdem=healdem_packing(X, r, L, stretch))
    spec["packing"] = {"mat": yade_mat({**MAT, "mu": 0.0, "kt": 0.0}), "X": L_si(X).tolist(), "radius": L_si(r).tolist(),
                       "L": L_si(L).tolist(), "stretch": stretch.tolist(), "dt": units.to_si(DT, "time")}
    with tempfile.TemporaryDirectory() as work:
        y = run_yade(spec, work)
    F = lambda v: units.from_si(v, "force")  # noqa: E731
    for name in paths:
        arrays[f"{name}_fn_yade"], arrays[f"{name}_ft_yade"] = F(y[f"{name}_fn"]), F(y[f"{name}_ft"])
    arrays["packing_force_yade"] = F(y["packing_force"])
    return arrays, summarize(arrays)


def summarize(a):
    """The largest differences, relative to the path's largest |fn| (pairs) or to each step's
    largest particle force (packing)."""
    out = {}
    for name in ("coincide", "adhesive", "tangential"):
        scale = np.abs(a[f"{name}_fn_yade"]).max()
        out[f"{name}_fn_max_rel"] = float(np.abs(a[f"{name}_fn_healdem"] - a[f"{name}_fn_yade"]).max() / scale)
    fh, fy = a["packing_force_healdem"], a["packing_force_yade"]
    per_step = np.abs(fh - fy).max(axis=(1, 2)) / np.maximum(np.abs(fy).max(axis=(1, 2)), 1e-300)
    loaded = np.abs(fy).max(axis=(1, 2)) > 0
    out["packing_max_rel"] = float(per_step[loaded].max())
    out["packing_steps"] = int(len(fh))
    return out


def figures(a, folder):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = pathlib.Path(folder)
    ds = float(a["delta_star"])
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6))
    for ax, name in zip(axes[:2], ("coincide", "adhesive")):
        d = a[f"{name}_delta"] / ds
        ax.plot(d, a[f"{name}_fn_healdem"] * 1e3, lw=2.2, label="healdem", color="C0")
        ax.plot(d, a[f"{name}_fn_yade"] * 1e3, lw=1, ls="--", label="YADE LudingPM", color="C3")
        ax.set_xlabel("overlap δ/δ*")
        ax.set_ylabel("normal force fn [N]")
        ax.set_title(f"pair: {name}", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    ax = axes[2]
    u = a["tangential_u"] * 1e3
    ax.plot(u, a["tangential_ft_healdem"] * 1e3, lw=2.2, label="healdem |ft|", color="C0")
    ax.plot(u, a["tangential_ft_yade"] * 1e3, lw=1, ls="--", label="YADE |ft|", color="C3")
    expected = MAT["mu"] * np.maximum(0, a["tangential_fn_healdem"] + MAT["kc"] * a["tangential_delta"]) * 1e3
    ax.plot(u, expected, lw=0.8, ls=":", color="k", label="μ max(0, fn + kc δ)")
    ax.set_xlabel("tangential displacement [µm]")
    ax.set_ylabel("|ft| [N]")
    ax.set_title("pair: sliding; Coulomb limit differs", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    with atomic_path(folder / "yade_crosscheck_pair.png") as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    fh, fy = a["packing_force_healdem"], a["packing_force_yade"]
    k = np.arange(len(fh))
    ax.plot(k, np.abs(fy).max(axis=(1, 2)) * 1e3, label="YADE: max |F_i| [N]", color="C3")
    ax.plot(k, np.abs(fh - fy).max(axis=(1, 2)) * 1e3, label="max |F_i(healdem) - F_i(YADE)| [N]", color="C0")
    ax.set_yscale("log")
    ax.set_xlabel("step (strain e: 0 → 0.04 → 0 → 0.025)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("64-sphere periodic packing, affine deformation", fontsize=9)
    fig.tight_layout()
    with atomic_path(folder / "yade_crosscheck_packing.png") as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True, help="results folder")
    ap.add_argument("--figures", help="folder for the two figures of doc/yade.md")
    ap.add_argument("--small", action="store_true", help="shorter paths (the tests)")
    args = ap.parse_args(argv)
    arrays, summary = crosscheck(args.small)
    out = pathlib.Path(args.out)
    with atomic_path(out / "result.npz") as tmp:
        with open(tmp, "wb") as f:
            np.savez(f, **arrays)
    with atomic_path(out / "summary.json") as tmp:
        tmp.write_text(json.dumps(summary, indent=2) + "\n")
    if args.figures:
        figures(arrays, args.figures)
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
