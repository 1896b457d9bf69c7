#!/usr/bin/python3
"""What a neighbour-list rebuild costs, in steps (doc/performance.md "A rebuild"): the reference
packing, static, run with a rebuild every step and without, both in one process per tree and
round (rep by rep, taking turns), the trees taking turns round after round; prints each round and
the median over rounds.

    /usr/bin/python3 scripts/bench/rebuild_cost.py TREE [TREE ...] [--rounds 3] [--threads 1]
        [--tile 1] [--steps 1000]

A tree is a source folder with build/python built in it (this one: .). Both figures come from one
process because this VM runs a process at one of two speeds, about 1.35x apart in every part of
a step alike and kept for the process' life (doc/benchmarks/log.md, run (e)): a step and a
rebuild timed in different processes may be timed at different speeds.
"""
import argparse
import json
import pathlib
import statistics
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]


def worker(tree, cfg):
    """Both timings in this process, healdem from `tree`: ms per step without and with a rebuild
    every step (the median rep of each)."""
    sys.path.insert(0, str(pathlib.Path(tree).resolve() / "build" / "python"))
    sys.path.insert(0, str(ROOT / "scripts" / "bench"))
    import healdem
    from bench_vs_yade import bench_scene

    s, collider = bench_scene(healdem, cfg)
    times = {0: [], 1: []}
    for rep in range(-1, cfg["reps"]):
        for every in (0, 1):
            collider.rebuild_every = every
            steps = max(cfg["steps"] // 4, 2) if rep < 0 else cfg["steps"]  # rep -1: warm-up
            t0 = time.perf_counter()
            s.run(steps)
            if rep >= 0:
                times[every].append((time.perf_counter() - t0) / steps * 1e3)
    return {"step": statistics.median(times[0]), "both": statistics.median(times[1]), "drops": s.crowded_drops}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("trees", nargs="*")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--tile", type=int, default=1, help="the packing tiled tile^3 times (4: N = 110592)")
    ap.add_argument("--steps", type=int, default=1000, help="steps per rep (3 reps of each, the median kept)")
    ap.add_argument("--worker", nargs=2, metavar=("TREE", "CFG"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        print(json.dumps(worker(args.worker[0], json.loads(args.worker[1]))))
        return
    if not args.trees:
        ap.error("name at least one tree (a source folder with build/python built in it, this one: .)")
    cfg = {"packing": str(ROOT / "scripts/data/packing_1728_periodic.txt"), "tile": args.tile,
           "threads": args.threads, "steps": args.steps, "reps": 3}
    got = {tree: [] for tree in args.trees}
    for r in range(args.rounds):
        for tree in args.trees:
            out = subprocess.run([sys.executable, __file__, "--worker", tree, json.dumps(cfg)], capture_output=True,
                                 text=True, check=True)
            m = json.loads(out.stdout.strip().splitlines()[-1])
            got[tree].append((m["both"] - m["step"]) / m["step"])
            print(f"round {r + 1} {tree}: step {m['step']:.4g} ms, step + rebuild {m['both']:.4g} ms, "
                  f"a rebuild costs {got[tree][-1]:.2f} steps" + (f" ({m['drops']} crowded drops)" if m["drops"] else ""),
                  flush=True)
    for tree, costs in got.items():
        print(f"{tree}: a rebuild costs {statistics.median(costs):.2f} steps (median of {len(costs)} rounds), "
              f"threads {args.threads}, N = {1728 * args.tile ** 3}")


if __name__ == "__main__":
    main()
