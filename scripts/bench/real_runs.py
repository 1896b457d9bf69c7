#!/usr/bin/python3
"""The speed of the real runs beside the static benchmark at the same N and effect set
(doc/performance.md "Real runs"): each preparation stage from its saved state (its walls, modes
and engines as the preparation left them; the stages whose state the folder keeps: a sweep's
tablet folders keep them, scripts/data/tablet_1728 does not), a compression with fast local
healing from the prepared tablet, and the static reference packing (periodic, no walls) with the
same material switches. Each case in its own process, CPU time per step over `steps` steps after
`warmup`, interleaved over `rounds`, the median; 1 thread.

    /usr/bin/python3 scripts/bench/real_runs.py TABLET_DIR [--steps 3000] [--warmup 500] [--rounds 3]
        [--build BUILD/python]
    /usr/bin/python3 scripts/bench/real_runs.py TABLET_DIR --worker compression [--build B]   # one case
"""
import argparse
import json
import pathlib
import statistics
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
# stage -> the static benchmark's material switches with the same effects
STATIC = {"1_loose": {"mu": 0.0, "kc": 0.0}, "2_sintering": {"kc": 0.0}, "3_release": {}, "4a_relaxation": {},
          "4b_symmetric": {}, "4c_x_fixed": {}, "compression": {}}


def worker(case, folder, steps, warmup, build):
    sys.path.insert(0, str(build))
    sys.path.insert(0, str(ROOT / "tests" / "python"))
    import healdem

    if case.startswith("static:"):
        from scenes import periodic_packing

        s = periodic_packing(material=healdem.HealMat(**STATIC[case[7:]]), velocity=0.0, adopt=True)
        s.dt = 5e-6
    else:
        folder = pathlib.Path(folder)
        if case == "compression":
            from healdem import compression, tablet

            s, params = tablet.load_tablet(folder)  # the prepared tablet, as a compression starts from it
            compression.setup(s, compression.CompressionParams(healing="local"), params)
        else:
            s = healdem.Scene.load(str(folder / f"{case}.hdem"))
            s.engines = [e for e in s.engines if not isinstance(e, healdem.Recorder)]
    s.log = None
    s.threads = 1  # a state file keeps the thread count it was run with; CPU time is one thread's
    s.run(warmup)
    t = time.process_time()
    s.run(steps)
    return (time.process_time() - t) / steps * 1e3, s.n, s.n_contacts


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("tablet")
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--warmup", type=int, default=500)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--worker")
    ap.add_argument("--build", default=str(ROOT / "build" / "python"),
                    help="the healdem package's folder (another build, for an A/B of one case)")
    a = ap.parse_args()
    if a.worker:
        print(json.dumps(worker(a.worker, a.tablet, a.steps, a.warmup, a.build)))
        return
    folder = pathlib.Path(a.tablet)
    stages = [s for s in STATIC if s == "compression" or (folder / f"{s}.hdem").exists()]
    cases = [c for s in stages for c in (s, "static:" + s)]
    times = {c: [] for c in cases}
    info = {}
    for _ in range(a.rounds):
        for c in cases:
            out = subprocess.run([sys.executable, __file__, a.tablet, "--worker", c, "--steps", str(a.steps),
                                  "--warmup", str(a.warmup), "--build", a.build], capture_output=True, text=True,
                                 check=True)
            ms, n, contacts = json.loads(out.stdout.strip().splitlines()[-1])
            times[c].append(ms)
            info[c] = (n, contacts)
    rows = []
    for s in stages:
        real, static = statistics.median(times[s]), statistics.median(times["static:" + s])
        rows.append({"run": s, "ms_per_step": real, "contacts": info[s][1], "static_ms_per_step": static,
                     "static_contacts": info["static:" + s][1], "ratio": real / static})
    print(json.dumps({"n": info[stages[0]][0], "steps": a.steps, "rounds": a.rounds, "rows": rows}, indent=2))


if __name__ == "__main__":
    main()
