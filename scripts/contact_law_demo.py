#!/usr/bin/python3
"""The contact law, drawn by the production code (README command 1).

Drives two spheres of the paper's material (Herbst & Luding 2008, Table 1) through the LawTester
and regenerates the pictures of doc/model.md:
  fig1_force_overlap.png     the paper's Fig. 1 loop: loading, unloading, adhesive branch,
                             reloading and the reversible k2 branch past δ*;
  tangential_stick_slip.png  a stick-slip loop at constant overlap;
with the data behind them as CSV and a summary.json of every parameter.

    /usr/bin/python3 scripts/contact_law_demo.py [--out DIR]
"""
import argparse
import json
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import healdem  # noqa: E402
from healdem.io import atomic_path  # noqa: E402

RADIUS = 0.005  # a0 [mm]
BRANCH_STYLE = {
    healdem.Branch.LOADING: ("virgin loading $k_1\\delta$", "tab:blue"),
    healdem.Branch.UNLOADING: ("un/reloading $k^*(\\delta-\\delta_0)$", "tab:green"),
    healdem.Branch.LIMIT: ("limit branch $k_2(\\delta-\\delta_f)$", "tab:purple"),
    healdem.Branch.ADHESIVE: ("adhesive branch $-k_c\\delta$", "tab:red"),
}


def segments(*legs, points=400):
    """Concatenate linear ramps between the given overlaps."""
    out = [np.array([legs[0]])]
    for a, b in zip(legs[:-1], legs[1:]):
        out.append(np.linspace(a, b, points + 1)[1:])
    return np.concatenate(out)


def force_overlap_loop(mat):
    tester = healdem.LawTester(mat, mat, radius_i=RADIUS, radius_j=RADIUS)
    ds = tester.phys.delta_star
    delta = segments(0.0, 0.6 * ds, 0.1 * ds, 1.5 * ds, 1e-9 * ds)
    return tester, tester.drive_overlap(delta)


def stick_slip_loop(mat):
    tester = healdem.LawTester(mat, mat, radius_i=RADIUS, radius_j=RADIUS)
    ds = tester.phys.delta_star
    tester.drive_overlap(np.linspace(0, 0.5 * ds, 200))  # load, then shear at fixed overlap
    n = 4000
    u = np.zeros((n, 2))
    u[:, 0] = 2.5e-3 * np.sin(np.linspace(0, 4 * np.pi, n))
    return tester, tester.drive_overlap(np.full(n, 0.5 * ds), tangential=u), u[:, 0]


def plot_force_overlap(tester, rec, mat, path):
    p = tester.phys
    ds, df = p.delta_star, p.delta_f
    fig, ax = plt.subplots(figsize=(7, 5))
    x, f = rec["delta"] / ds, rec["f_hys"] / (mat.k2 * df)
    ax.plot(x, f, color="0.75", lw=3, zorder=1)
    for k in np.linspace(0, len(x) - 2, 9)[1:-1].astype(int):  # direction of travel
        ax.annotate("", (x[k + 1], f[k + 1]), (x[k - 6], f[k - 6]),
                    arrowprops=dict(arrowstyle="-|>", color="k", lw=1), zorder=3)
    for branch, (label, color) in BRANCH_STYLE.items():
        on = rec["branch"] == int(branch)
        ax.scatter(x[on], f[on], s=4, color=color, label=label, zorder=2)
    d = np.linspace(0, 1.6 * ds, 50)
    ax.plot(d / ds, mat.k1 * d / (mat.k2 * df), "k:", lw=0.8)
    ax.plot(d / ds, mat.k2 * (d - df) / (mat.k2 * df), "k:", lw=0.8)
    ax.plot(d / ds, -mat.kc * d / (mat.k2 * df), "k:", lw=0.8)
    fc = -mat.kc * mat.k2 * df / (mat.kc + mat.k2)  # paper eq. 2
    ax.axhline(fc / (mat.k2 * df), color="tab:red", ls="--", lw=0.8)
    ax.annotate("$f_{c,\\max}$ (eq. 2)", (1.2, fc / (mat.k2 * df)), va="bottom", color="tab:red")
    ax.axvline(1.0, color="0.5", lw=0.6)
    ax.annotate("$\\delta^*$", (1.01, 1.5), color="0.4")
    ax.set_xlabel("overlap $\\delta/\\delta^*$")
    ax.set_ylabel("$f_{hys}/(k_2\\delta_f)$")
    ax.set_title("Luding's normal force law (healdem LawTester, kc/k2 = %.2g)" % (mat.kc / mat.k2))
    ax.legend(loc="upper left", fontsize=8)
    ax.grid(alpha=0.3)
    save_figure(fig, path)


def plot_stick_slip(tester, rec, u, mat, path):
    fn = rec["fn"][0]
    delta = rec["delta"][0]
    limit = mat.mu * (fn + tester.contact_kc * delta)
    fig, ax = plt.subplots(figsize=(7, 5))
    ft = rec["ft"][:, 0]
    ax.plot(u * 1e3, ft * 1e3, color="0.6", lw=1)
    ax.scatter(u[~rec["slip"]] * 1e3, ft[~rec["slip"]] * 1e3, s=3, color="tab:blue", label="stick: $-k_t\\xi$")
    ax.scatter(u[rec["slip"]] * 1e3, ft[rec["slip"]] * 1e3, s=3, color="tab:orange",
               label="slip: $\\mu(f_n+k_c\\delta)$")
    for s in (1, -1):
        ax.axhline(s * limit * 1e3, color="k", ls=":", lw=0.8)
    ax.set_xlabel("tangential displacement $u_x$ [µm]")
    ax.set_ylabel("tangential force $f_{t,x}$ [N]")
    ax.set_title("Stick-slip at $\\delta = \\delta^*/2$ (Coulomb limit shifted by adhesion)")
    ax.legend(loc="lower left", fontsize=8)
    ax.grid(alpha=0.3)
    save_figure(fig, path)


def save_figure(fig, path):
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)


def save_csv(rec, path):
    with atomic_path(path) as tmp:
        healdem.LawTester.frame(rec).to_csv(tmp, index=False, float_format="%.12g")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("out/contact_law"),
                        help="output folder (default: out/contact_law)")
    args = parser.parse_args(argv)
    out = args.out.resolve()

    # The elasto-plastic-adhesive part, as in the paper's Fig. 1: no viscosity.
    mat = healdem.HealMat(gamma_n=0.0, gamma_t=0.0)
    tester, loop = force_overlap_loop(mat)
    plot_force_overlap(tester, loop, mat, out / "fig1_force_overlap.png")
    save_csv(loop, out / "fig1_force_overlap.csv")
    shear_tester, shear, u = stick_slip_loop(mat)
    plot_stick_slip(shear_tester, shear, u, mat, out / "tangential_stick_slip.png")
    save_csv(shear, out / "tangential_stick_slip.csv")

    p = tester.phys
    summary = {
        "healdem_version": healdem.__version__,
        "material": {k: getattr(mat, k) for k in ("density", "k1", "k2", "kc", "kt", "mu", "gamma_n", "gamma_t", "phi_f")},
        "radius": RADIUS,
        "dt": tester.dt,
        "delta_f": p.delta_f,
        "delta_star": p.delta_star,
        "f_c_max_eq2": -mat.kc * mat.k2 * p.delta_f / (mat.kc + mat.k2),
        "f_min_simulated": float(loop["f_hys"].min()),
        "units": "mm, mg, µs; force 1e3 N",
    }
    with atomic_path(out / "summary.json") as tmp:
        tmp.write_text(json.dumps(summary, indent=2) + "\n")
    print(f"contact law: f_min = {summary['f_min_simulated']:.6g}, eq. 2 gives {summary['f_c_max_eq2']:.6g}")
    print(f"figures and data written to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
