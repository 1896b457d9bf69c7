#!/usr/bin/python3
"""Self-healing, shown in minutes (README command 1).

Compresses a tablet without healing, with fast local healing (1/τD = 250, α = 0.9, kSH = 5) and
with pre-emptive healing (every kc = kSH), prints σmax/σ0 of each and the gains over no healing,
and writes the stress-strain figure and the three results folders. The tablet is a small one
prepared here; with --stored, the paper-size one of scripts/data/tablet_1728/.

What it trades for speed (the embedded default, about 5 minutes on 2 cores): N = 216 instead of
1728, a shortened relaxation (t0 = 2.5, tr1 = 10, tr2 = tr3 = 2.5 µs instead of 12.5, 200, 50,
50) and a faster compression (τcos = 32 instead of 320, A_cos = 0.04 mm on a tablet half as long:
ε_cos = 2 A_cos/L0 = 1.41 against the paper's 0.706, a strain rate 20 times the paper's).
doc/validation.md sets its gains beside the paper-size run's.

    /usr/bin/python3 scripts/self_healing_demo.py [--out out/self_healing] [--threads 1]
                                                  [--n 216] [--tau-cos 32]
"""
import argparse
import json
import pathlib
import sys
import time

from healdem import compression, tablet
from healdem.io import atomic_path

ROOT = pathlib.Path(__file__).resolve().parents[1]
STORED = ROOT / "scripts" / "data" / "tablet_1728"
SMALL = dict(t_max1=10.0, t_max2=10.0, t0=2.5, tr1=10.0, tr2=2.5, tr3=2.5)
CASES = {"none": {}, "fast": dict(healing="local", tau_d=0.004), "preemptive": dict(healing="preemptive")}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="out/self_healing", help="folder of the results (default: %(default)s)")
    ap.add_argument("--threads", type=int, default=1, help="threads (default: %(default)s)")
    ap.add_argument("--n", type=int, default=216, help="particles of the small tablet (default: %(default)s)")
    ap.add_argument("--tau-cos", type=float, default=32.0, help="compression period [µs] (default: %(default)s)")
    ap.add_argument("--stored", action="store_true", help="use the stored paper-size tablet (if present)")
    args = ap.parse_args()
    out = pathlib.Path(args.out)
    started = time.monotonic()
    if args.stored and (STORED / "tablet.hdem").exists():
        folder = STORED
        print(f"tablet: the stored paper-size one, {folder}")
    else:
        folder = out / f"tablet_{args.n}"
        print(f"tablet: preparing N = {args.n} in {folder} (shortened relaxation: {SMALL})", flush=True)
        tablet.prepare(folder, n=args.n, seed=1, threads=args.threads, **SMALL)
    runs = {name: compression.compress(folder, out / name, threads=args.threads, tau_cos=args.tau_cos, strain=0.05,
                                       **kw) for name, kw in CASES.items()}
    summaries = {name: summary for name, (_, summary) in runs.items()}
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 4))
    base = summaries["none"]["sigma_max_over_sigma0"]
    print(f"\nN = {summaries['none']['n']}, tau_cos = {args.tau_cos:g} µs, to strain 0.05:")
    for name, (series, s) in runs.items():
        gain = s["sigma_max_over_sigma0"] / base - 1
        ax.plot(series["strain"], series["stress_over_sigma0"], label=f"{name}: σmax/σ0 = {s['sigma_max_over_sigma0']:.3g}")
        print(f"  {name:>10}: sigma_max/sigma0 = {s['sigma_max_over_sigma0']:.4g} at strain {s['strain_at_peak']:.4f}"
              f" ({gain:+.0%} over none), {s['healing_events']} healing events, xi_max = {s['xi_max']:.2f}")
    ax.set_xlabel("strain ε")
    ax.set_ylabel("axial stress σ/σ0")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    with atomic_path(out / "stress_strain.png") as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    gains = {name: summaries[name]["sigma_max_over_sigma0"] / base - 1 for name in CASES}
    with atomic_path(out / "summary.json") as tmp:
        tmp.write_text(json.dumps({"tablet": str(folder), "tau_cos": args.tau_cos, "gains_over_none": gains,
                                   "cases": summaries, "wall_clock_s": time.monotonic() - started}, indent=2) + "\n")
    print(f"\nwrote {out}/stress_strain.png, {out}/summary.json and the results folders "
          f"{', '.join(str(out / n) for n in CASES)} ({time.monotonic() - started:.0f} s)")


if __name__ == "__main__":
    sys.exit(main())
