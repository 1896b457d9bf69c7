#!/usr/bin/python3
"""A sweep over α, τD and kSH (three values each, 27 compressions of one small tablet) with
healdem.sweep: one folder per run, one row per run in OUT/sweep.csv (its parameters and summary).

    /usr/bin/python3 scripts/sweep.py [--out out/sweep] [--n 125] [--tau-cos 16] [--workers 2]

The same as `python3 -m healdem sweep --out OUT --prepare n=125 ... --grid alpha=0.5,0.9,1.1
--grid tau_d=2,0.2,0.004 --grid k_sh=2,5,50 --set healing=local` (doc/sweeps.md); rerunning it
skips the runs done and resumes the interrupted ones.
"""
import argparse
import pathlib

from healdem import sweep

ALPHA = (0.5, 0.9, 1.1)
RATE = (0.5, 5.0, 250.0)   # 1/τD [1/µs]
K_SH = (2.0, 5.0, 50.0)
SHORT = dict(t0=2.5, tr1=10.0, tr2=2.5, tr3=2.5)  # a shortened relaxation (doc/protocol.md)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="out/sweep", help="the sweep folder (default: %(default)s)")
    ap.add_argument("--n", type=int, default=125, help="particles of the tablet (default: %(default)s)")
    ap.add_argument("--tau-cos", type=float, default=16.0, help="compression period [µs] (default: %(default)s)")
    ap.add_argument("--strain", type=float, default=0.05, help="final strain (default: %(default)s)")
    ap.add_argument("--workers", type=int, default=2, help="processes (default: %(default)s)")
    ap.add_argument("--tablet", help="an existing tablet folder (default: prepare one in OUT/tablets/)")
    args = ap.parse_args()
    out = pathlib.Path(args.out)
    where = dict(tablet=args.tablet) if args.tablet else dict(prepare=dict(n=args.n, **SHORT))
    table = sweep.run(out, grid={"alpha": ALPHA, "tau_d": [1 / r for r in RATE], "k_sh": K_SH},
                      fixed={"healing": "local", "tau_cos": args.tau_cos, "strain": args.strain},
                      workers=args.workers, **where)
    table["inv_tau_d"] = 1 / table["tau_d"]
    print(table[["alpha", "inv_tau_d", "k_sh", "sigma_max_over_sigma0", "strain_at_peak", "xi_max",
                 "healing_events"]].to_string(index=False))
    print(f"wrote {out / 'sweep.csv'}")


if __name__ == "__main__":
    main()
