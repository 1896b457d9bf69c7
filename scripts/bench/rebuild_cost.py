#!/usr/bin/python3
"""What a neighbour-list rebuild costs, in steps (doc/performance.md "A rebuild"): the reference
packing, static, run with a rebuild every step and without, by each tree's own bench_vs_yade.py
worker in fresh processes, the trees taking turns round after round (a slow spell of the shared
machine hits all of them); prints each round and the median over rounds.

    /usr/bin/python3 scripts/bench/rebuild_cost.py TREE [TREE ...] [--rounds 3] [--threads 1]
        [--tile 1] [--steps 1000]

A tree is a source folder with build/python built in it (this one: .).
"""
import argparse
import pathlib
import statistics

from ab_compare import run

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("trees", nargs="+")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--tile", type=int, default=1, help="the packing tiled tile^3 times (4: N = 110592)")
    ap.add_argument("--steps", type=int, default=1000, help="steps per rep (3 reps, the median kept)")
    args = ap.parse_args()
    cfg = {"packing": str(ROOT / "scripts/data/packing_1728_periodic.txt"), "tile": args.tile, "material": {},
           "threads": args.threads, "dt": 5e-6, "warmup": max(args.steps // 4, 2), "steps": args.steps, "reps": 3,
           "shuffle": False}
    got = {tree: [] for tree in args.trees}
    for r in range(args.rounds):
        for tree in args.trees:
            step = run(tree, {**cfg, "rebuild_every": 0}, False)
            both = run(tree, {**cfg, "rebuild_every": 1}, False)
            got[tree].append((both - step) / step)
            print(f"round {r + 1} {tree}: step {step:.4g} ms, step + rebuild {both:.4g} ms, "
                  f"a rebuild costs {got[tree][-1]:.2f} steps", flush=True)
    for tree, costs in got.items():
        print(f"{tree}: a rebuild costs {statistics.median(costs):.2f} steps (median of {len(costs)} rounds), "
              f"threads {args.threads}, N = {1728 * args.tile ** 3}")


if __name__ == "__main__":
    main()
