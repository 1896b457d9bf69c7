#!/usr/bin/python3
"""The paper's Fig. 8: the paper-size tablet compressed quasi-statically (τcos = 320 µs to ε = 0.05)
without healing, with slow (1/τD = 0.5) and fast (1/τD = 250) local healing and with pre-emptive
healing (α = 0.9, kc = 1, kSH = 5), beside the paper's claims: σmax +25 %, +100 % and +150 % over no
healing, about 2,500 healing events at 1/τD = 250 (Herbst & Luding 2008 Sect. 5.1-5.2, Figs. 8-9).

    /usr/bin/python3 scripts/fig8.py [--tablet scripts/data/tablet_1728] [--out doc/results/fig8]
                                     [--cases none,slow,fast,preemptive] [--threads 1]
                                     [--tau-cos 320] [--strain 0.05]

Each case is one results folder, OUT/<case>/ (healdem.load_results). A case already done is read
back; an interrupted one resumes from OUT/<case>.partial/. Each case takes about half an hour
on one core of the 2-core VM (5.5e6 steps): to use both cores, run two processes with two
--cases lists, then once more with no --cases left to run (--figure-only) for the figure and the
table. The figure (OUT/fig8.png) and table (OUT/fig8.csv) show the cases that are done.
"""
import argparse
import pathlib
import sys

from healdem import compression, load_results
from healdem.io import atomic_path

ROOT = pathlib.Path(__file__).resolve().parents[1]
FIXED = dict(alpha=0.9, k_sh=5.0)
CASES = {  # name: (healing parameters, the paper's gain in σmax over no healing, its label)
    "none": (dict(healing="none"), 0.0, "no healing (kc = 1)"),
    "slow": (dict(healing="local", tau_d=2.0), 0.25, "slow detection, 1/τD = 0.5"),
    "fast": (dict(healing="local", tau_d=0.004), 1.00, "fast detection, 1/τD = 250"),
    "preemptive": (dict(healing="preemptive"), 1.50, "pre-emptive (kc = kSH = 5)"),
}
PAPER_EVENTS_FAST = 2500  # "approximately 2,500 damage detection events" up to ε = 0.05 (Fig. 9)


def table(done):
    import pandas as pd

    base = done["none"][1]["sigma_max_over_sigma0"] if "none" in done else float("nan")
    rows = []
    for name, (series, s) in done.items():
        rows.append({"case": name, "sigma_max_over_sigma0": s["sigma_max_over_sigma0"],
                     "gain_over_none": s["sigma_max_over_sigma0"] / base - 1, "paper_gain": CASES[name][1],
                     "strain_at_peak": s["strain_at_peak"], "elastic_slope": s["elastic_slope"],
                     "xi_max": s["xi_max"], "detections": s["detections"], "healing_events": s["healing_events"],
                     "healed_particles": s["healed_particles"], "steps": s["steps"],
                     "wall_clock_s": s["wall_clock_s"], "ms_per_step": s["ms_per_step"]})
    return pd.DataFrame(rows)


def figure(done, rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4), gridspec_kw={"width_ratios": [1.6, 1]})
    for name in reversed(list(CASES)):  # top to bottom as in the paper's legend
        if name in done:
            series, s = done[name]
            ax.plot(series["strain"], series["stress_over_sigma0"], lw=1.2,
                    label=f"{CASES[name][2]}: σmax/σ0 = {s['sigma_max_over_sigma0']:.3g}")
    ax.set_xlabel("strain ε")
    ax.set_ylabel("axial stress σ/σ0")
    n = next(iter(done.values()))[1]["n"]
    p = next(iter(done.values()))[1]["params"]["compression"]
    ax.set_title(f"healdem, N = {n}, τcos = {p['tau_cos']:g} µs, α = 0.9, kSH = 5", fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    healed = rows[rows["case"] != "none"]
    x = range(len(healed))
    bx.bar([i - 0.2 for i in x], 100 * healed["gain_over_none"], 0.4, label="healdem")
    bx.bar([i + 0.2 for i in x], 100 * healed["paper_gain"], 0.4, label="paper (Sect. 5.1)")
    bx.set_xticks(list(x), list(healed["case"]))
    bx.set_ylabel("σmax gain over no healing [%]")
    if "fast" in done:
        s = done["fast"][1]
        bx.set_title(f"fast: {s['detections']} detections, {s['healing_events']} events (paper ~{PAPER_EVENTS_FAST})",
                     fontsize=8)
    bx.legend(fontsize=8)
    bx.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return fig


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tablet", default=str(ROOT / "scripts" / "data" / "tablet_1728"),
                    help="tablet folder (default: %(default)s)")
    ap.add_argument("--out", default=str(ROOT / "doc" / "results" / "fig8"), help="results (default: %(default)s)")
    ap.add_argument("--cases", default=",".join(CASES), help="cases to run, comma-separated (default: %(default)s)")
    ap.add_argument("--figure-only", action="store_true", help="run nothing: the figure and table of the cases done")
    ap.add_argument("--threads", type=int, default=1, help="threads per case (default: %(default)s)")
    ap.add_argument("--tau-cos", type=float, default=320.0, help="compression period [µs] (default: %(default)s)")
    ap.add_argument("--strain", type=float, default=0.05, help="final strain (default: %(default)s)")
    args = ap.parse_args()
    out = pathlib.Path(args.out)
    todo = [] if args.figure_only else [c for c in args.cases.split(",") if c]
    unknown = [c for c in todo if c not in CASES]
    if unknown:
        ap.error(f"--cases: unknown {', '.join(unknown)}; valid: {', '.join(CASES)}")
    for name in todo:
        compression.compress(args.tablet, out / name, threads=args.threads, tau_cos=args.tau_cos, strain=args.strain,
                             **FIXED, **CASES[name][0])
    done = {name: load_results(out / name) for name in CASES if (out / name / "summary.json").exists()}
    if not done:
        print(f"no case done in {out} yet")
        return 1
    rows = table(done)
    with atomic_path(out / "fig8.csv") as tmp:
        rows.to_csv(tmp, index=False, float_format="%.6g")
    with atomic_path(out / "fig8.png") as tmp:
        figure(done, rows).savefig(tmp, dpi=120, format="png")
    print(rows[["case", "sigma_max_over_sigma0", "gain_over_none", "paper_gain", "detections", "healing_events",
                "wall_clock_s"]].to_string(index=False))
    print(f"wrote {out / 'fig8.png'} and {out / 'fig8.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
