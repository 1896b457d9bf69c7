#!/usr/bin/python3
"""What the Verlet skin costs in a real run (doc/accuracy-cost.md "Engine options"): the fast
healing compression of a tablet at the paper's settings, from its start, with the collider's
skin at several multiples of the mean radius (0.2: the default). Each case in its own process,
CPU time per step over `steps` steps after `warmup`, interleaved over `rounds`, the median;
1 thread. Also per case: the listed pairs, the list builds, and whether the particles end where
the default skin's run leaves them (bit for bit: the skin may change what a step costs, never a
number).

    /usr/bin/python3 scripts/bench/skin_cost.py [TABLET_DIR] [--factors 0.05,0.1,0.2,0.4,0.8]
        [--steps 20000] [--warmup 1000] [--rounds 3] [--tau-cos 320] [--dt-tc 0]

With --tau-cos 32 --dt-tc 0.05 --steps 114000 the steps cover a whole compression to ε = 0.05,
so the builds counted are the run's.
"""
import argparse
import hashlib
import json
import pathlib
import statistics
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]


def worker(folder, factor, steps, warmup, tau_cos, dt_tc):
    import numpy as np  # healdem as the caller finds it (installed, or PYTHONPATH: a pinned build)

    import healdem
    from healdem import compression, tablet

    s, params = tablet.load_tablet(folder)
    kw = dict(healing="local", tau_d=0.004, tau_cos=tau_cos, **({"dt_tc": dt_tc} if dt_tc else {}))  # a pinned
    compression.setup(s, compression.CompressionParams(**kw), params)  # build may predate dt_tc
    collider = next(e for e in s.engines if isinstance(e, healdem.Collider))
    collider.skin = factor * params["radius_mean"]
    s.log = None
    s.run(warmup)
    builds = collider.rebuilds
    t = time.process_time()
    s.run(steps)
    ms = (time.process_time() - t) / steps * 1e3
    digest = hashlib.sha256(np.ascontiguousarray(s.pos).tobytes()).hexdigest()[:16]
    return {"ms_per_step": ms, "listed": len(s.contact_pairs), "contacts": s.n_contacts,
            "builds": collider.rebuilds - builds, "positions": digest}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("tablet", nargs="?", default=str(ROOT / "scripts" / "data" / "tablet_1728"))
    ap.add_argument("--factors", default="0.05,0.1,0.2,0.4,0.8", help="skins as multiples of the mean radius")
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--warmup", type=int, default=1000)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--tau-cos", type=float, default=320.0, help="the compression's period [µs]")
    ap.add_argument("--dt-tc", type=float, default=0.0, help="its Δt as a fraction of tc (0: the tablet's)")
    ap.add_argument("--worker", type=float, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker is not None:
        print(json.dumps(worker(a.tablet, a.worker, a.steps, a.warmup, a.tau_cos, a.dt_tc)))
        return 0
    factors = [float(f) for f in a.factors.split(",")]
    times, info = {f: [] for f in factors}, {}
    for _ in range(a.rounds):
        for f in factors:
            out = subprocess.run([sys.executable, __file__, a.tablet, "--worker", str(f), "--steps", str(a.steps),
                                  "--warmup", str(a.warmup), "--tau-cos", str(a.tau_cos), "--dt-tc", str(a.dt_tc)],
                                 capture_output=True, text=True, check=True)
            row = json.loads(out.stdout.strip().splitlines()[-1])
            times[f].append(row.pop("ms_per_step"))
            info[f] = row
    base = statistics.median(times[0.2]) if 0.2 in times else None
    rows = [{"skin_over_radius": f, "ms_per_step": statistics.median(times[f]), "rounds_ms": times[f], **info[f],
             **({"vs_default": statistics.median(times[f]) / base} if base else {}),
             **({"same_positions_as_default": info[f]["positions"] == info[0.2]["positions"]} if 0.2 in info else {})}
            for f in factors]
    print(json.dumps({"tablet": a.tablet, "steps": a.steps, "warmup": a.warmup, "rounds": a.rounds,
                      "tau_cos": a.tau_cos, "dt_tc": a.dt_tc, "rows": rows},
                     indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
