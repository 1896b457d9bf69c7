"""The reference packing (scripts/data/packing_1728_periodic.txt, README.md there): reading, tiling, the
command-line options every benchmark script shares, and the result record they print.

Plain Python (no numpy), so that YADE's interpreter, LAMMPS's driver and healdem's benchmark
read the packing with the same code.
"""
import json
import os
import statistics
import sys

DEFAULT_PACKING = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "data",
                               "packing_1728_periodic.txt")


def add_run_options(parser):
    """--packing, --tile, --dt, --warmup, --steps, --reps: the same meaning in every engine's script."""
    parser.add_argument("--packing", default=DEFAULT_PACKING)
    parser.add_argument("--tile", type=int, default=1, help="replicate the box K x K x K")
    parser.add_argument("--dt", type=float, default=5e-6)
    parser.add_argument("--warmup", type=int, default=2000)
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--reps", type=int, default=3)


def read_packing(path):
    """Return (box edges [Lx, Ly, Lz], list of (x, y, z, r)) from the reference format."""
    box, spheres = None, []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            if line.startswith("#"):
                words = line.split()
                if box is None and "L=" in words:
                    i = words.index("L=")
                    box = [float(w) for w in words[i + 1:i + 4]]
                continue
            x, y, z, r = (float(w) for w in line.split()[:4])
            spheres.append((x, y, z, r))
    if box is None:
        raise ValueError("%s: no 'L= Lx Ly Lz' header" % path)
    return box, spheres


def tile_packing(box, spheres, k):
    """Replicate the periodic box k x k x k times."""
    if k == 1:
        return box, spheres
    out = [(x + i * box[0], y + j * box[1], z + l * box[2], r)
           for i in range(k) for j in range(k) for l in range(k)
           for (x, y, z, r) in spheres]
    return [k * b for b in box], out


def print_result(engine, version, law, n_particles, n_contacts, threads, dt, args, ms, disp, **extra):
    """Print the median line and, last, the one-line JSON record bench_vs_yade.py reads: the
    keys every engine's script reports (ms per step of each timed run and their median, ns per
    contact-step, the largest displacement over the timed runs), then the engine's own extras."""
    med = statistics.median(ms)
    print("median %.4f ms/step = %.1f ns per contact-step" % (med, med * 1e6 / n_contacts))
    result = {
        "engine": engine, "version": version, "law": law, "n_particles": n_particles,
        "n_contacts": n_contacts, "threads": threads, "dt": dt, "steps": args.steps, "reps": args.reps,
        "ms_per_step": ms, "ms_per_step_median": med, "ns_per_contact_step": med * 1e6 / n_contacts,
        "max_displacement": disp[-1],
    }
    result.update(extra)
    sys.stdout.flush()
    print(json.dumps(result))
    sys.stdout.flush()
