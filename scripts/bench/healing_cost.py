#!/usr/bin/python3
"""What the HealingEngine costs per step (doc/performance.md "Healing"): the reference packing
(periodic, N = 1728, the paper's material with kc = 1), 1 thread, without a HealingEngine and
with one at 1/τD = 250 (a sweep every 800 steps), 1/τD = 2.5e4 (every 8) and τD = 0 (every
step). α = 2 so that nothing heals and every variant computes the same contacts; each variant
runs in its own process, interleaved over `rounds`, the median reported. Times are the process's
CPU time per step (on one thread it is the step's cost, and less disturbed by other processes
than wall-clock time; this VM has no hardware counters for perf stat).

    /usr/bin/python3 scripts/bench/healing_cost.py [--steps 4000] [--rounds 5] [--build build]
"""
import argparse
import json
import os
import pathlib
import statistics
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
VARIANTS = {"no HealingEngine": None, "1/tau_d = 250": 0.004, "1/tau_d = 25000": 4e-5, "tau_d = 0": 0.0}


def worker(build, tau_d, steps):
    sys.path.insert(0, str(ROOT / build / "python"))
    sys.path.insert(0, str(ROOT / "tests" / "python"))
    import healdem
    from scenes import periodic_packing

    s = periodic_packing(material=healdem.HealMat(kc=1.0), velocity=0.0, adopt=True)
    if tau_d is not None:
        s.engines.insert(3, healdem.HealingEngine(alpha=2.0, tau_d=tau_d))
    s.log = None
    s.dt = 5e-6
    s.run(500)
    t = time.process_time()
    s.run(steps)
    return (time.process_time() - t) / steps * 1e3


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=4000)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--build", default="build")
    ap.add_argument("--worker", nargs=2)
    a = ap.parse_args()
    if a.worker:
        tau = None if a.worker[0] == "none" else float(a.worker[0])
        print(json.dumps(worker(a.build, tau, int(a.worker[1]))))
        return
    times = {k: [] for k in VARIANTS}
    for _ in range(a.rounds):
        for name, tau in VARIANTS.items():
            cmd = [sys.executable, __file__, "--build", a.build, "--worker", "none" if tau is None else repr(tau),
                   str(a.steps)]
            out = subprocess.run(cmd, capture_output=True, text=True, check=True)
            times[name].append(json.loads(out.stdout.strip().splitlines()[-1]))
    base = statistics.median(times["no HealingEngine"])
    result = {"machine": os.uname().nodename, "cpus": os.cpu_count(), "steps": a.steps, "rounds": a.rounds,
              "ms_per_step": {k: statistics.median(v) for k, v in times.items()},
              "ratio": {k: statistics.median(v) / base for k, v in times.items()}}
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
