#!/usr/bin/python3
"""Interleaved A/B of healdem builds (doc/performance.md): each tree's own bench_vs_yade.py worker
runs one configuration in a fresh process, A and B taking turns round after round, so that a slow
spell of the shared machine hits both; the median over rounds of each run's median rep is printed.

    /usr/bin/python3 scripts/bench/ab_compare.py A_TREE B_TREE [--rounds 5] [--steps 5000]
        [--threads 1] [--tile 1] [--shuffle] [--rebuild-every 0] [--busy]

A tree is a source folder with build/python built in it.
"""
import argparse
import json
import pathlib
import statistics
import subprocess
import sys


def run(tree, cfg, busy):
    hog = subprocess.Popen([sys.executable, "-c", "while True: pass"]) if busy else None
    try:
        out = subprocess.run([sys.executable, str(pathlib.Path(tree) / "scripts/bench/bench_vs_yade.py"), "--worker",
                              json.dumps(cfg)], capture_output=True, text=True, check=True)
    finally:
        if hog:
            hog.kill()
            hog.wait()
    return json.loads(out.stdout.strip().splitlines()[-1])["ms_per_step_median"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--warmup", type=int, default=1000)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--tile", type=int, default=1)
    ap.add_argument("--shuffle", action="store_true")
    ap.add_argument("--rebuild-every", type=int, default=0)
    ap.add_argument("--busy", action="store_true")
    args = ap.parse_args()
    root = pathlib.Path(__file__).resolve().parents[2]
    cfg = {"packing": str(root / "scripts/data/packing_1728_periodic.txt"), "tile": args.tile, "material": {},
           "threads": args.threads, "dt": 5e-6, "warmup": args.warmup, "steps": args.steps, "reps": args.reps,
           "shuffle": args.shuffle, "rebuild_every": args.rebuild_every}
    got = {"A": [], "B": []}
    for _ in range(args.rounds):
        for key, tree in (("A", args.a), ("B", args.b)):
            got[key].append(run(tree, cfg, args.busy))
    for key in got:
        print(f"{key}: {statistics.median(got[key]):.4f} ms/step (rounds {'/'.join(f'{v:.4f}' for v in got[key])})")
    print(f"B/A: {statistics.median(got['B']) / statistics.median(got['A']):.3f}")


if __name__ == "__main__":
    main()
