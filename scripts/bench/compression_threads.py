#!/usr/bin/python3
"""One and two threads on a paper-size healing compression, taking turns in one process
(doc/performance.md "Two threads"): the stored tablet (scripts/data/tablet_1728, or TABLET),
`compression.setup` with fast local healing, a warm-up on each thread count, then `reps` pairs of
`steps`-step runs, 1 then 2 threads. Wall clock per step, the medians and each pair's ratio. The
VM this project is measured on runs a process at one of two speeds for its whole life
(benchmarks/log.md), which hits both thread counts of one process alike: compare builds by
ratios, processes alternating.

    /usr/bin/python3 scripts/bench/compression_threads.py [--tablet DIR] [--steps 2000] [--reps 6]
        [--warmup 500] [--build BUILD/python]
"""
import argparse
import json
import pathlib
import statistics
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--tablet", default=str(ROOT / "scripts" / "data" / "tablet_1728"))
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--reps", type=int, default=6)
    ap.add_argument("--warmup", type=int, default=500)
    ap.add_argument("--build", default=str(ROOT / "build" / "python"), help="the healdem package's folder")
    a = ap.parse_args()
    sys.path.insert(0, a.build)
    from healdem import compression, tablet

    s, params = tablet.load_tablet(a.tablet)
    compression.setup(s, compression.CompressionParams(healing="local"), params)
    s.log = None
    for threads in (2, 1):
        s.threads = threads
        s.run(a.warmup)
    ms = {1: [], 2: []}
    for _ in range(a.reps):
        for threads in (1, 2):
            s.threads = threads
            t = time.perf_counter()
            s.run(a.steps)
            ms[threads].append((time.perf_counter() - t) / a.steps * 1e3)
    one, two = statistics.median(ms[1]), statistics.median(ms[2])
    print(f"1 thread {one:.4f} ms/step, 2 threads {two:.4f}: {one / two:.2f}x; "
          f"pairs of reps {[round(x / y, 2) for x, y in zip(ms[1], ms[2])]}", file=sys.stderr)
    print(json.dumps({"ms_per_step_1": one, "ms_per_step_2": two, "speedup": one / two, "reps_1": ms[1],
                      "reps_2": ms[2], "steps": a.steps, "n_particles": s.n, "n_contacts": s.n_contacts}))


if __name__ == "__main__":
    main()
