#!/usr/bin/python3
"""A sweep over α, τD and kSH (three values each, 27 compressions of one small tablet), collected
into one pandas table (sweep.csv: one row per run, its parameters and summary).

    /usr/bin/python3 scripts/sweep.py [--out out/sweep] [--n 125] [--tau-cos 16] [--workers 2]

Runs go to separate processes (concurrent.futures), each into its own results folder; a sweep
interrupted and started again skips the runs already done (their folders are complete or absent).
"""
import argparse
import concurrent.futures as cf
import itertools
import pathlib

import pandas as pd

import healdem
from healdem import compression, tablet
from healdem.io import atomic_path

ALPHA = (0.5, 0.9, 1.1)
RATE = (0.5, 5.0, 250.0)   # 1/τD [1/µs]
K_SH = (2.0, 5.0, 50.0)


def one(args):
    folder, out, alpha, rate, k_sh, tau_cos, strain = args
    compression.compress(folder, out, healing="local", alpha=alpha, tau_d=1 / rate, k_sh=k_sh, tau_cos=tau_cos,
                         strain=strain, progress=False)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="out/sweep")
    ap.add_argument("--n", type=int, default=125, help="particles of the tablet (default: %(default)s)")
    ap.add_argument("--tau-cos", type=float, default=16.0, help="compression period [µs] (default: %(default)s)")
    ap.add_argument("--strain", type=float, default=0.05, help="final strain (default: %(default)s)")
    ap.add_argument("--workers", type=int, default=2, help="processes (default: %(default)s)")
    ap.add_argument("--tablet", help="an existing tablet folder (default: prepare one in OUT/tablet)")
    args = ap.parse_args()
    out = pathlib.Path(args.out)
    folder = pathlib.Path(args.tablet) if args.tablet else out / "tablet"
    if not args.tablet:
        tablet.prepare(folder, n=args.n, t0=2.5, tr1=10.0, tr2=2.5, tr3=2.5, progress=False)
    jobs = [(folder, out / f"a{a:g}_r{r:g}_k{k:g}", a, r, k, args.tau_cos, args.strain)
            for a, r, k in itertools.product(ALPHA, RATE, K_SH)]
    with cf.ProcessPoolExecutor(args.workers) as pool:
        done = list(pool.map(one, jobs))
    rows = []
    for path in done:
        _, s = healdem.load_results(path)
        p = s.pop("params")["compression"]
        rows.append({"alpha": p["alpha"], "inv_tau_d": 1 / p["tau_d"], "k_sh": p["k_sh"], **s, "folder": str(path)})
    table = pd.DataFrame(rows)
    with atomic_path(out / "sweep.csv") as tmp:
        table.to_csv(tmp, index=False)
    print(table[["alpha", "inv_tau_d", "k_sh", "sigma_max_over_sigma0", "strain_at_peak", "xi_max",
                 "healing_events"]].to_string(index=False))
    print(f"wrote {out / 'sweep.csv'}")


if __name__ == "__main__":
    main()
