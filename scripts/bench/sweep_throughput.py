#!/usr/bin/python3
"""What a sweep's machinery costs (doc/sweeps.md "What it costs"), side by side in one run:

1. throughput: the same runs with 1 and with 2 local workers (runs per hour, and the ratio);
2. scheduling overhead per run: a sweep of many tiny runs, its wall clock against the sum of its
   runs' own wall clocks over the workers, locally and through a Dask LocalCluster.

    /usr/bin/python3 scripts/bench/sweep_throughput.py [--n 216] [--runs 4] [--tiny 24] [--out FILE.json]

Run it on a quiet machine (nothing else busy: pause long runs with kill -STOP, then -CONT).
"""
import argparse
import json
import os
import pathlib
import platform
import tempfile
import time

import healdem
from healdem import sweep

SHORT = dict(t_max1=10.0, t_max2=10.0, t0=2.5, tr1=10.0, tr2=2.5, tr3=2.5)


def timed(out, **kw):
    start = time.monotonic()
    table = sweep.run(out, progress=False, **kw)
    return time.monotonic() - start, table


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=216, help="particles of the tablet (default: %(default)s)")
    ap.add_argument("--runs", type=int, default=4, help="runs of the throughput test (default: %(default)s)")
    ap.add_argument("--tau-cos", type=float, default=16.0, help="their τcos [µs] (default: %(default)s)")
    ap.add_argument("--tiny", type=int, default=24, help="runs of the overhead test (default: %(default)s)")
    ap.add_argument("--out", type=pathlib.Path, help="also write the results as JSON here")
    a = ap.parse_args()
    root = pathlib.Path(tempfile.mkdtemp(prefix="sweep_bench_"))
    tab = root / "tablet"
    healdem.tablet.prepare(tab, n=a.n, progress=False, **SHORT)
    alphas = [0.5 + 0.1 * k for k in range(a.runs)]
    work = dict(tablet=tab, grid={"alpha": alphas}, fixed={"healing": "local", "tau_cos": a.tau_cos, "strain": 0.03})
    res = {"machine": f"{platform.node()} {os.cpu_count()} cores, {platform.processor() or platform.machine()}",
           "healdem": healdem.results.version(), "n": a.n, "runs": a.runs, "tau_cos": a.tau_cos}
    for workers in (1, 2):
        wall, table = timed(root / f"w{workers}", workers=workers, **work)
        res[f"wall_{workers}_workers_s"] = wall
        res[f"run_wall_clock_{workers}_workers_s"] = float(table["wall_clock_s"].sum())
        print(f"{a.runs} runs, {workers} worker(s): {wall:.1f} s ({3600 * a.runs / wall:.0f} runs/h), "
              f"runs' own {table['wall_clock_s'].sum():.1f} s", flush=True)
    res["throughput_2_over_1"] = res["wall_1_workers_s"] / res["wall_2_workers_s"]
    print(f"throughput, 2 workers over 1: {res['throughput_2_over_1']:.2f}x")

    tiny = dict(tablet=tab, grid={"alpha": [0.1 * k for k in range(a.tiny)]},
                fixed={"healing": "local", "tau_cos": 8.0, "strain": 0.0005, "record_every": 100})
    wall, table = timed(root / "tiny_local", workers=2, **tiny)
    over = (wall - table["wall_clock_s"].sum() / 2) / a.tiny
    res.update(tiny_runs=a.tiny, tiny_local_wall_s=wall, tiny_local_overhead_per_run_s=over)
    print(f"{a.tiny} tiny runs, 2 local workers: {wall:.1f} s, overhead {over:.2f} s per run "
          "(start of the pool and the tablet's load and hash included)", flush=True)
    try:
        import distributed
    except ImportError:
        print("no Dask (apt-get install python3-distributed): its row skipped")
    else:
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as c, \
                distributed.Client(c) as client:
            wall, table = timed(root / "tiny_dask", scheduler=client, **tiny)
        over = (wall - table["wall_clock_s"].sum() / 2) / a.tiny
        res.update(tiny_dask_wall_s=wall, tiny_dask_overhead_per_run_s=over)
        print(f"{a.tiny} tiny runs, Dask LocalCluster of 2 workers: {wall:.1f} s, overhead {over:.2f} s per run")
    if a.out:
        from healdem.io import atomic_path

        with atomic_path(a.out) as tmp:
            tmp.write_text(json.dumps(res, indent=2) + "\n")
        print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
