#!/usr/bin/python3
"""healdem against Debian's YADE 2023.02a, side by side in one invocation (doc/performance.md).

Both engines (and Debian's LAMMPS, gran/hooke/history, scripts/bench/lammps_granular.py, when
installed: `apt-get install -y lammps`) run the reference packing (scripts/data/packing_1728_periodic.txt, 1728
spheres, periodic, ~5,930 contacts) statically with Δt = 5e-6 and Luding's law: healdem's
Law2_ScGeom_HealPhys_Luding with every effect on, YADE's Law2_ScGeom_LudingPhys_Basic
(scripts/bench/yade_luding.py). Each configuration runs in a fresh process: warm-up steps, then
`reps` timed runs of `steps` steps. Also measured: healdem with reduced effect sets (what each
effect costs), 1 vs 2 threads (also taking turns in one process: this VM runs a process at one of
two speeds, doc/benchmarks/log.md run (e)), and N scaling by tiling the periodic packing K³ times
(1.7e3, 1.4e4, 1.1e5 particles) with peak memory per particle.

    /usr/bin/python3 scripts/bench/bench_vs_yade.py [--steps 20000] [--warmup 2000] [--reps 3]
                                                   [--quick] [--out results.json]

The last line printed is one JSON object (n_particles, n_contacts, threads, healdem_ms_per_step,
yade_ms_per_step, ...).
"""
import argparse
import json
import os
import pathlib
import platform
import resource
import shutil
import statistics
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from packing import read_packing, tile_packing  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
PACKING = ROOT / "scripts" / "data" / "packing_1728_periodic.txt"

# Effect sets: the material keyword arguments that switch effects off.
EFFECT_SETS = {
    "full law": {},
    "no friction": {"mu": 0.0},
    "no adhesion": {"kc": 0.0},
    "no viscosity": {"gamma_n": 0.0, "gamma_t": 0.0},
    "elastic-plastic only": {"mu": 0.0, "kc": 0.0, "gamma_n": 0.0, "gamma_t": 0.0},
}


def read_packing_arrays(path, tile):
    """Positions (N,3), radii (N,) and box (3,) of the packing tiled tile³ times."""
    import numpy as np

    box, spheres = tile_packing(*read_packing(path), tile)
    data = np.array(spheres)
    return data[:, :3], data[:, 3], np.array(box)


def bench_scene(healdem, cfg):
    """The benchmark's scene from `cfg` (packing, tile, and optionally shuffle, material, dt,
    threads, rebuild_every) with the given healdem module; returns it and its Collider."""
    pos, radii, box = read_packing_arrays(cfg["packing"], cfg["tile"])
    if cfg.get("shuffle"):  # particle indices in random order (the order YADE's makeCloud gives)
        import numpy as np

        order = np.random.default_rng(1).permutation(len(pos))
        pos, radii = pos[order], radii[order]
    s = healdem.Scene()
    s.log = None
    s.add_material(healdem.HealMat(**cfg.get("material", {})))
    s.add_spheres(pos, radii)
    s.set_periodic(box)
    s.dt = cfg.get("dt", 5e-6)
    s.threads = cfg.get("threads", 1)
    collider = healdem.Collider(rebuild_every=cfg.get("rebuild_every", 0))
    s.engines = [healdem.ForceResetter(), collider, healdem.InteractionLoop(), healdem.NewtonIntegrator()]
    return s, collider


def worker(cfg):
    """One healdem configuration in this (fresh) process; returns a dict of measurements."""
    base_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    sys.path.insert(0, str(ROOT / "build" / "python"))
    import healdem

    s, collider = bench_scene(healdem, cfg)
    # "alternate": 1 and 2 threads rep by rep in this one process (this VM runs a process at one
    # of two speeds, about 1.35x apart and kept for its life: a ratio of two processes may mix them).
    counts = (1, 2) if cfg.get("alternate") else (cfg["threads"],)
    for threads in reversed(counts):
        s.threads = threads
        s.run(cfg["warmup"])
    rebuilds0 = collider.rebuilds
    by_threads = {t: [] for t in counts}
    for _ in range(cfg["reps"]):
        for threads in counts:
            s.threads = threads
            t0 = time.perf_counter()
            s.run(cfg["steps"])
            by_threads[threads].append((time.perf_counter() - t0) / cfg["steps"] * 1e3)
    times = by_threads[counts[-1]]
    peak_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    ms = statistics.median(times)
    extra = {}
    if cfg.get("alternate"):
        extra = {"ms_per_step_1_thread": statistics.median(by_threads[1]), "ms_per_step_by_threads": by_threads,
                 "thread_speedup": statistics.median(by_threads[1]) / ms}
    return extra | {
        "engine": "healdem", "effects": s.engines[2].kernel, "n_particles": s.n, "n_contacts": int(s.n_contacts),
        "pairs": len(s.contact_pairs), "threads": s.threads, "ms_per_step": times, "ms_per_step_median": ms,
        "ns_per_contact_step": ms * 1e6 / s.n_contacts, "ns_per_particle_step": ms * 1e6 / s.n,
        "steps": cfg["steps"], "rebuilds_while_timed": collider.rebuilds - rebuilds0,
        "crowded_drops": s.crowded_drops,  # runs that went on with one thread (a crowded machine)
        "peak_bytes_per_particle": (peak_kib - base_rss) * 1024 / s.n,
    }


def run_worker(cfg, busy=False):
    """One configuration in a fresh process; with `busy`, another process keeps one core busy
    meanwhile (a shared machine, or a sweep running beside it)."""
    hog = subprocess.Popen([sys.executable, "-c", "while True: pass"]) if busy else None
    try:
        out = subprocess.run([sys.executable, __file__, "--worker", json.dumps(cfg)], capture_output=True,
                             text=True, check=True)
    finally:
        if hog:
            hog.kill()
            hog.wait()
    return json.loads(out.stdout.strip().splitlines()[-1])


def run_yade(args, threads, tile=1):
    cmd = ["yade", "-j", str(threads), "-n", "-x", str(ROOT / "scripts" / "bench" / "yade_luding.py"),
           "--packing", str(args.packing), "--tile", str(tile), "--threads", str(threads), "--dt", str(args.dt),
           "--warmup", str(args.warmup), "--steps", str(args.steps), "--reps", str(args.reps)]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True, cwd="/tmp")
    return json.loads(out.stdout.strip().splitlines()[-1])


def fmt(values):
    return "/".join(f"{v:.4f}" for v in values)


def run_lammps(args, ranks):
    """LAMMPS gran/hooke/history on the same packing (scripts/bench/lammps_granular.py), or None
    if Debian's lammps is not installed."""
    if shutil.which("lmp") is None:
        print("LAMMPS skipped: `apt-get install -y lammps` provides /usr/bin/lmp")
        return None
    cmd = [sys.executable, str(ROOT / "scripts" / "bench" / "lammps_granular.py"), "--packing", str(args.packing),
           "--ranks", str(ranks), "--dt", str(args.dt), "--warmup", str(args.warmup), "--steps", str(args.steps),
           "--reps", str(args.reps)]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True, cwd="/tmp")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("--packing", type=pathlib.Path, default=PACKING)
    ap.add_argument("--dt", type=float, default=5e-6)
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--warmup", type=int, default=2000)
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=3, help="turns of every engine (the median round is reported)")
    ap.add_argument("--quick", action="store_true", help="2000 steps, 1 rep, 1 round, no tile-4 run (a smoke test)")
    ap.add_argument("--out", type=pathlib.Path, help="also write all results as JSON here")
    args = ap.parse_args()
    if args.worker:
        print(json.dumps(worker(json.loads(args.worker))))
        return
    if args.quick:
        args.steps, args.warmup, args.reps, args.rounds = 2000, 500, 1, 1

    def cfg(material=None, threads=1, tile=1, steps=None):
        return {"packing": str(args.packing), "tile": tile, "material": material or {}, "threads": threads,
                "dt": args.dt, "warmup": max(200, args.warmup // tile**3), "steps": steps or args.steps,
                "reps": args.reps}

    print(f"machine: {platform.node()} {platform.processor() or platform.machine()}, {os.cpu_count()} cores; "
          f"dt = {args.dt}, {args.steps} timed steps x {args.reps} after {args.warmup} warm-up, {args.rounds} rounds")
    # The engines take turns, round after round, so that a slow spell of this shared VM hits
    # all of them; each configuration reports the median over rounds of its median rep.
    # The effect sets and the N scaling take their turns in every round as well.
    tiles = (1, 2) if args.quick else (1, 2, 4)
    runs = {key: [] for key in ("yade1", "yade2", "healdem1", "healdem2", "lammps1", "lammps2")}
    runs |= {f"effects:{name}": [] for name in EFFECT_SETS} | {f"tile:{tile}": [] for tile in tiles}
    # The engine review's cases (doc/benchmarks/log.md, run of 2026-12-16), on 1 and 2
    # threads: particle indices shuffled, at N = 1728 and tiled 4^3 (1.1e5); the tiled packing in
    # its file order; a rebuild every 10 steps; another process busy on one core.
    big = 2 if args.quick else 4
    cases = {"shuffled": {"shuffle": True}, f"tile{big}": {"tile": big},
             f"tile{big} shuffled": {"tile": big, "shuffle": True}, "rebuild every 10": {"rebuild_every": 10},
             "busy core": {"busy": True}}
    runs |= {f"case:{name}:{t}": [] for name in cases for t in (1, 2)}
    # And the file order on 1 and 2 threads taking turns in one process (the worker's "alternate").
    runs["case:one process"] = []
    for _ in range(args.rounds):
        for threads in (1, 2):
            runs[f"yade{threads}"].append(run_yade(args, threads))
            runs[f"healdem{threads}"].append(run_worker(cfg(threads=threads)))
            runs[f"lammps{threads}"].append(run_lammps(args, threads))
        for name, material in EFFECT_SETS.items():
            runs[f"effects:{name}"].append(run_worker(cfg(material)))
        for tile in tiles:
            runs[f"tile:{tile}"].append(run_worker(cfg(tile=tile, steps=max(200, args.steps // tile**3))))
        runs["case:one process"].append(run_worker(cfg(threads=2) | {"alternate": True}))
        for name, case in cases.items():
            for threads in (1, 2):
                c = cfg(threads=threads, tile=case.get("tile", 1), steps=max(200, args.steps // case.get("tile", 1)**3))
                c |= {k: v for k, v in case.items() if k in ("shuffle", "rebuild_every")}
                runs[f"case:{name}:{threads}"].append(run_worker(c, busy=case.get("busy", False)))

    def pick(key):
        got = [r for r in runs[key] if r]
        if not got:
            return None
        best = sorted(got, key=lambda r: r["ms_per_step_median"])[len(got) // 2]
        return dict(best, rounds=[r["ms_per_step_median"] for r in got])

    results = {"yade": {t: pick(f"yade{t}") for t in (1, 2)}, "healdem": {t: pick(f"healdem{t}") for t in (1, 2)},
               "lammps": {t: pick(f"lammps{t}") for t in (1, 2)}, "effects": {}, "scaling": {}}
    for threads in (1, 2):
        y, h = results["yade"][threads], results["healdem"][threads]
        print(f"{threads} thread(s): healdem {h['ms_per_step_median']:.4f} ms/step "
              f"({h['ns_per_contact_step']:.1f} ns/contact-step, {h['n_contacts']} contacts; rounds {fmt(h['rounds'])}), "
              f"YADE {y['ms_per_step_median']:.4f} ms/step ({y['ns_per_contact_step']:.1f} ns, "
              f"{y['n_contacts']} contacts; rounds {fmt(y['rounds'])}): healdem/YADE time ratio "
              f"{h['ms_per_step_median'] / y['ms_per_step_median']:.3f}"
              f" (healdem {y['ms_per_step_median'] / h['ms_per_step_median']:.2f}x faster)")
    h1, h2 = results["healdem"][1], results["healdem"][2]
    print(f"healdem 2 threads vs 1: {h1['ms_per_step_median'] / h2['ms_per_step_median']:.2f}x")
    for ranks, h in ((1, h1), (2, h2)):
        lmp = results["lammps"][ranks]
        if lmp:
            print(f"LAMMPS gran/hooke/history, {ranks} rank(s): {lmp['ms_per_step_median']:.4f} ms/step "
                  f"({lmp['ns_per_contact_step']:.1f} ns/contact-step; rounds {fmt(lmp['rounds'])}); "
                  f"healdem ({ranks} thread(s)) / LAMMPS time ratio {h['ms_per_step_median'] / lmp['ms_per_step_median']:.3f}")
    for name in EFFECT_SETS:
        r = results["effects"][name] = pick(f"effects:{name}")
        print(f"effects '{name}' ({r['effects']}): {r['ms_per_step_median']:.4f} ms/step, "
              f"{r['ns_per_contact_step']:.1f} ns/contact-step; rounds {fmt(r['rounds'])}")
    for tile in tiles:
        r = results["scaling"][tile] = pick(f"tile:{tile}")
        print(f"N = {r['n_particles']}: {r['ns_per_particle_step']:.1f} ns/particle-step, "
              f"peak {r['peak_bytes_per_particle']:.0f} bytes/particle ({r['steps']} steps; rounds "
              f"{fmt(r['rounds'])} ms/step)")
    results["cases"] = {}
    for name in cases:
        r1, r2 = pick(f"case:{name}:1"), pick(f"case:{name}:2")
        results["cases"][name] = {1: r1, 2: r2}
        print(f"{name} (N = {r1['n_particles']}): 1 thread {r1['ms_per_step_median']:.4f} ms/step, 2 threads "
              f"{r2['ms_per_step_median']:.4f} ms/step (2 vs 1: {r1['ms_per_step_median'] / r2['ms_per_step_median']:.2f}x;"
              f" rounds {fmt(r1['rounds'])} / {fmt(r2['rounds'])})")
    r = results["cases"]["one process"] = pick("case:one process")
    print(f"one process, file order (N = {r['n_particles']}), 1 and 2 threads rep by rep in one process: 1 thread "
          f"{r['ms_per_step_1_thread']:.4f} ms/step, 2 threads {r['ms_per_step_median']:.4f} ms/step (2 vs 1: "
          f"{r['thread_speedup']:.2f}x; rounds' 2 vs 1 "
          f"{fmt([g['thread_speedup'] for g in runs['case:one process'] if g])})")
    if args.out:
        args.out.write_text(json.dumps(results, indent=1) + "\n")
    y1 = results["yade"][1]
    print(json.dumps({
        "n_particles": h1["n_particles"], "n_contacts": h1["n_contacts"], "threads": 1,
        "healdem_ms_per_step": h1["ms_per_step_median"], "yade_ms_per_step": y1["ms_per_step_median"],
        "healdem_ns_per_contact_step": h1["ns_per_contact_step"], "yade_ns_per_contact_step": y1["ns_per_contact_step"],
        "speedup_vs_yade": y1["ms_per_step_median"] / h1["ms_per_step_median"],
        "healdem_2_threads_ms_per_step": h2["ms_per_step_median"],
        "yade_2_threads_ms_per_step": results["yade"][2]["ms_per_step_median"],
        "thread_speedup": h1["ms_per_step_median"] / h2["ms_per_step_median"],
        "lammps_ms_per_step": (results["lammps"][1] or {}).get("ms_per_step_median"),
        "lammps_2_ranks_ms_per_step": (results["lammps"][2] or {}).get("ms_per_step_median"),
    }))


if __name__ == "__main__":
    main()
