#!/usr/bin/python3
"""Self-healing at the paper's size, in minutes (README command 1).

Compresses the stored paper-size tablet (scripts/data/tablet_1728: N = 1728, the paper's
four-step preparation) at the paper's quasi-static rate (τcos = 320 µs) to ε = 0.05 without
healing, with fast local healing (1/τD = 250, α = 0.9, kSH = 5) and with pre-emptive healing
(every kc = kSH): Fig. 8 of Herbst & Luding 2008 but its slow case. Prints σmax/σ0 of each and
the gains over no healing beside the paper's, and writes the stress-strain figure and the sweep
folder of the three runs (a rerun resumes, or reuses what is done).

What it trades for speed: the `fast` preset's time step, Δt = tc/20 instead of the paper's
5e-6 µs ≈ tc/96, 4.8 times fewer steps; its errors stay below the scatter between tablets
(doc/accuracy-cost.md). `--preset paper` runs the paper's own Δt (about 5 times longer).

    /usr/bin/python3 scripts/self_healing_demo.py [--out out/self_healing] [--tablet DIR]
                                                  [--preset fast] [--tau-cos 320] [--workers 3]
"""
import argparse
import json
import pathlib
import sys
import time

import healdem
from healdem import presets, sweep
from healdem.io import atomic_path

ROOT = pathlib.Path(__file__).resolve().parents[1]
STORED = ROOT / "scripts" / "data" / "tablet_1728"
CASES = {"none": {"healing": "none"}, "fast": {"healing": "local", "tau_d": 0.004},
         "preemptive": {"healing": "preemptive"}}
PAPER_GAIN = {"fast": 1.0, "preemptive": 1.5}  # Herbst & Luding 2008 Sect. 5: about +100 % and +150 %


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="out/self_healing", help="folder of the results (default: %(default)s)")
    ap.add_argument("--tablet", default=str(STORED), help="the tablet folder (default: the stored paper-size one)")
    ap.add_argument("--preset", default="fast", choices=list(presets.PRESETS),
                    help="compression settings, doc/accuracy-cost.md (default: %(default)s)")
    ap.add_argument("--tau-cos", type=float, default=320.0, help="compression period [µs] (default: %(default)s)")
    ap.add_argument("--workers", type=int, default=3, help="runs side by side: the three at once, so that they "
                    "end together on 2 cores (default: %(default)s)")
    args = ap.parse_args(argv)
    out = pathlib.Path(args.out)
    started = time.monotonic()
    runs = [presets.preset(args.preset, tau_cos=args.tau_cos, strain=0.05, **kw) for kw in CASES.values()]
    settings = ", ".join(f"{k} = {v}" for k, v in presets.PRESETS[args.preset].items()) or "the paper's settings"
    print(f"tablet {args.tablet}; preset {args.preset} ({settings}), τcos = {args.tau_cos:g} µs: "
          f"{len(runs)} compressions on {args.workers} worker(s)", flush=True)
    try:
        table = sweep.run(out / "runs", runs=runs, tablet=args.tablet, workers=args.workers)
    except sweep.SweepFailed as e:
        print(f"self_healing_demo: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted: rerun the same command to resume", file=sys.stderr)
        return 130
    folders = dict(zip(table["healing"], table["folder"]))
    results = {name: healdem.load_results(out / "runs" / folders[kw["healing"]] / "result")
               for name, kw in CASES.items()}
    base = results["none"][1]["sigma_max_over_sigma0"]
    gains = {name: s["sigma_max_over_sigma0"] / base - 1 for name, (_, s) in results.items()}
    n = results["none"][1]["n"]
    print(f"\nN = {n}, τcos = {args.tau_cos:g} µs, Δt = {results['none'][1]['time_step']:.4g} µs, to strain 0.05:")
    for name, (_, s) in results.items():
        paper = f", the paper's about {PAPER_GAIN[name]:+.0%}" if name in PAPER_GAIN else ""
        print(f"  {name:>10}: sigma_max/sigma0 = {s['sigma_max_over_sigma0']:.4g} at strain {s['strain_at_peak']:.4f}"
              f" ({gains[name]:+.0%} over none{paper}), {s['healing_events']} healing events,"
              f" xi_max = {s['xi_max']:.2f}")
    figure(results, out / "stress_strain.png", f"N = {n}, τcos = {args.tau_cos:g} µs, preset {args.preset}")
    wall = time.monotonic() - started
    with atomic_path(out / "summary.json") as tmp:
        tmp.write_text(json.dumps({"tablet": str(args.tablet), "preset": args.preset, "tau_cos": args.tau_cos,
                                   "gains_over_none": gains, "cases": {k: s for k, (_, s) in results.items()},
                                   "wall_clock_s": wall}, indent=2) + "\n")
    print(f"\nwrote {out}/stress_strain.png, {out}/summary.json and the runs in {out}/runs ({wall:.0f} s)")
    return 0


def figure(results, path, title):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 4))
    for name, (series, s) in results.items():
        ax.plot(series["strain"], series["stress_over_sigma0"], label=f"{name}: σmax/σ0 = {s['sigma_max_over_sigma0']:.3g}")
    ax.set_xlabel("strain ε")
    ax.set_ylabel("axial stress σ/σ0")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8, loc="upper left")  # the curves rise from the origin: its corner stays empty
    ax.grid(alpha=0.3)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
