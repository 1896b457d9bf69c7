"""YADE half of the side-by-side DEM performance benchmark (static periodic packing).

Loads the reference packing (``scripts/data/packing_1728_periodic.txt``, see the
README.md beside it), optionally tiles it K x K x K, builds a periodic YADE scene with the
paper's Luding contact law (or Cundall-Strack as a second reference), warms up, then times
``O.run(steps, True)`` a few times and prints one JSON object as the very last line.

Usage (Debian's YADE 2023.02a; run from the repository root)::

    yade -n -x scripts/bench/yade_luding.py [script options]
    yade -j 2 -n -x scripts/bench/yade_luding.py --threads 2 [script options]
    yade -n -x scripts/bench/yade_luding.py --tile 2 --steps 500 --reps 1
    yade -n -x scripts/bench/yade_luding.py --law cundall

Script options: ``--packing PATH``, ``--tile K`` (1), ``--law luding|cundall`` (luding),
``--dt`` (5e-6), ``--warmup`` (2000), ``--steps`` (20000), ``--reps`` (3),
``--threads T`` (check only, see below), ``--verlet-dist`` (-0.5, see below).

How YADE passes arguments (``/usr/bin/yade``):

* YADE's own options (``-n`` no GUI, ``-x`` exit when the script ends, ``-j T`` threads) must
  come BEFORE the script name. Everything after the script name is handed to the script
  untouched as ``sys.argv[1:]`` (``sys.argv[0]`` is the script path), so ordinary argparse
  works. ``-j 2`` written after the script name is therefore NOT seen by YADE; this script
  refuses ``-j`` in its own arguments with a hint instead of silently running 1 thread.
* The thread count is fixed at start-up: ``yade -j T`` sets ``OMP_NUM_THREADS=T``; without
  ``-j`` YADE forces ``OMP_NUM_THREADS=1`` even when the variable is set in the environment.
  It cannot be changed from the script. ``--threads T`` is only a guard: the script exits
  with status 2 if ``O.numThreads != T`` (so results cannot be mislabelled). The JSON
  ``threads`` field is always ``O.numThreads``.
* Exceptions in the script are printed as a traceback and, with ``-x``, yade exits 1;
  ``sys.exit(n)`` propagates as exit status n.
* Start-up costs about 1.5 s (YADE import; it also opens an XML-RPC info port near 21000 and
  a TCP Python prompt near 9000 on localhost, harmless). Startup and scene construction are
  outside the timed region.

Model (units as in the packing: mm, density 2, so masses ~1e-6):

* ``luding``: LudingMat(k1=2.5, kp=5 (YADE's name for k2), kc=1, ks=1, G0=5e-5, PhiF=0.05,
  frictionAngle=atan(1) i.e. mu=1, density=2); Ip2_LudingMat_LudingMat_LudingPhys,
  Law2_ScGeom_LudingPhys_Basic. The Ip2 "reduces" two equal material values to the same
  value, so the per-contact parameters equal the material ones.
* ``cundall``: FrictMat + Ip2_FrictMat_FrictMat_FrictPhys + Law2_ScGeom_FrictPhys_CundallStrack.
  That Ip2 gives kn = 2*E1*R1*E2*R2/(E1*R1+E2*R2) (= E*R for equal spheres) and ks = kn*poisson.
  We take young = k1 / r_mean (2.5 / 0.005 = 500 for this packing) so kn = 2.5 = k1 for two
  mean-size spheres (the Luding loading stiffness that freshly created contacts use), and
  poisson = ks/k1 = 0.4 so the tangential stiffness is 1 like the Luding ks. No viscosity.
* Engines: ForceResetter, InsertionSortCollider([Bo1_Sphere_Aabb()], verletDist),
  InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [Ip2...], [Law2...]),
  NewtonIntegrator(damping=0, gravity=(0,0,0)). Contact detection distance factor is the
  default 1 (Bo1 aabbEnlargeFactor and Ig2 interactionDetectionFactor untouched), so an
  interaction becomes real exactly when spheres overlap, and the Luding law deletes it when
  the overlap becomes negative.
* verletDist (``--verlet-dist``, default -0.5): YADE's own default; negative means
  |v| x the smallest radius (0.5 x 0.003 = 1.5e-3 mm here, ~15 % of a mean diameter, like a
  LAMMPS skin of 0.15 d). Bounds are enlarged by that much and the collider only re-runs
  once a particle has moved farther than that, so with a static packing the collider runs
  at start, once more (called by hand) right after warm-up, and normally never during
  timing (``collider_runs_timed``; an occasional 1 comes from a rattler that has wandered
  1.5e-3 and costs about one step). The price is that the interaction container also holds
  non-real (potential) pairs, ~2-3 per real contact with -0.5 (``n_interactions``), which
  InteractionLoop visits every step; -0.1 is a few % faster per step on 1728 particles
  (noisy) but re-runs the collider every ~1000 steps, -0.2 about every 7000.

Timing: ``O.run(steps, True)`` returns through YADE's ``O.wait()``, which polls about every
40 ms, so each rep carries up to ~40 ms of slack: negligible for the default 20000 steps
(~20 s per rep), up to ~2 % for ``--steps 2000`` on 1728 particles.

Scaling: per-step cost grows faster than N in YADE here (tile 2: ~20 ms/step, ~2.5x the
ns per contact-step of tile 1, with no collider runs and the same with verletDist -0.1;
the profile is the ordinary Ig2/Law2/ScGeom functions, so probably cache misses).

The packing file has no contact history, so contacts are recreated fresh from the positions
(Luding: on the k1 loading branch; shear forces zero). Stress is therefore ~2.5 instead of 2
and the packing re-settles slightly; warm-up absorbs the transient. The remaining motion is
mostly rattlers (particles with no contacts) bouncing in their cages: ``max_displacement``
is usually such a rattler, while ``displacement_median`` shows the packing is static.

JSON fields: ``n_contacts`` = real contacts after the timed runs (``n_contacts_warmup``
after warm-up); ``ms_per_step`` one value per rep; ``ns_per_contact_step`` =
median ms/step / n_contacts; ``max_displacement`` (mm, minimum-image) over all timed reps.
Keys beyond the requested set are extra diagnostics.
"""

import argparse
import math
import os
import statistics
import sys
import time

# Under `yade -x`, __file__ is YADE's own launcher; the script's path is sys.argv[0].
sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])))
from packing import add_run_options, print_result, read_packing, tile_packing  # noqa: E402  (shared with the other scripts)

import yade
import yade.config
from yade import (Bo1_Sphere_Aabb, ForceResetter, FrictMat, Ig2_Sphere_Sphere_ScGeom,
                  InsertionSortCollider, InteractionLoop, Ip2_FrictMat_FrictMat_FrictPhys,
                  Ip2_LudingMat_LudingMat_LudingPhys, Law2_ScGeom_FrictPhys_CundallStrack,
                  Law2_ScGeom_LudingPhys_Basic, LudingMat, Matrix3, NewtonIntegrator, O,
                  utils)


# Paper's Luding parameters (see the packing README).
LUDING = dict(k1=2.5, kp=5.0, kc=1.0, ks=1.0, G0=5e-5, PhiF=0.05,
              frictionAngle=math.atan(1.0), density=2.0)

LAWS = {"luding": "Law2_ScGeom_LudingPhys_Basic",
        "cundall": "Law2_ScGeom_FrictPhys_CundallStrack"}


def parse_args(argv):
    if "-j" in argv or any(a.startswith("-j") and a[2:].isdigit() for a in argv):
        sys.exit("yade_luding.py: -j after the script name is not seen by YADE; write "
                 "'yade -j T -n -x scripts/bench/yade_luding.py --threads T ...'")
    p = argparse.ArgumentParser(prog="yade [-j T] -n -x yade_luding.py",
                                description="YADE static-packing benchmark (see docstring).")
    add_run_options(p)
    p.add_argument("--law", choices=sorted(LAWS), default="luding")
    p.add_argument("--threads", type=int, default=None,
                   help="expected thread count; must match 'yade -j T' (check only)")
    p.add_argument("--verlet-dist", type=float, default=-0.5,
                   help="InsertionSortCollider.verletDist (negative: times min radius)")
    return p.parse_args(argv)


def make_material(law, spheres):
    if law == "luding":
        return LudingMat(**LUDING), Ip2_LudingMat_LudingMat_LudingPhys(), \
            Law2_ScGeom_LudingPhys_Basic()
    r_mean = sum(s[3] for s in spheres) / len(spheres)
    young = LUDING["k1"] / r_mean                       # kn = E*R = k1 for mean spheres
    mat = FrictMat(young=young, poisson=LUDING["ks"] / LUDING["k1"],   # ks = kn*poisson
                   frictionAngle=LUDING["frictionAngle"], density=LUDING["density"])
    return mat, Ip2_FrictMat_FrictMat_FrictPhys(), Law2_ScGeom_FrictPhys_CundallStrack()


def build_scene(box, spheres, law, dt, verlet_dist):
    O.reset()
    O.periodic = True
    O.cell.hSize = Matrix3(box[0], 0, 0, 0, box[1], 0, 0, 0, box[2])
    mat, ip2, law2 = make_material(law, spheres)
    mat_id = O.materials.append(mat)
    O.bodies.append([utils.sphere((x, y, z), r, material=mat_id) for (x, y, z, r) in spheres])
    O.engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb()], verletDist=verlet_dist, label="collider"),
        InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [ip2], [law2]),
        NewtonIntegrator(damping=0, gravity=(0, 0, 0)),
    ]
    O.dt = dt
    return mat


def count_real():
    return O.interactions.countReal()


def positions():
    return [tuple(b.state.pos) for b in O.bodies]


def displacements(p0, p1, box):
    """Minimum-image displacement magnitudes between two position snapshots."""
    out = []
    for a, b in zip(p0, p1):
        s = 0.0
        for k in range(3):
            d = b[k] - a[k]
            d -= box[k] * round(d / box[k])
            s += d * d
        out.append(math.sqrt(s))
    return out


def count_rattlers():
    n = [0] * len(O.bodies)
    for I in O.interactions:
        if I.isReal:
            n[I.id1] += 1
            n[I.id2] += 1
    return sum(1 for c in n if c == 0)


def timed_runs(steps, reps):
    ms = []
    for rep in range(reps):
        t0 = time.perf_counter()
        O.run(steps, True)
        ms.append((time.perf_counter() - t0) / steps * 1e3)
        print("rep %d: %.4f ms/step  (%d real contacts)" % (rep + 1, ms[-1], count_real()))
        sys.stdout.flush()
    return ms


def main(argv):
    args = parse_args(argv)
    threads = O.numThreads
    if args.threads is not None and args.threads != threads:
        sys.stderr.write("ERROR: --threads %d but YADE runs %d thread(s); pass '-j %d' to "
                         "yade BEFORE the script name\n" % (args.threads, threads, args.threads))
        sys.exit(2)

    box, spheres = tile_packing(*read_packing(args.packing), args.tile)
    t0 = time.perf_counter()
    build_scene(box, spheres, args.law, args.dt, args.verlet_dist)
    print("YADE %s, law %s, %d particles, box %s, tile %d, threads %d, dt %g, verletDist %g"
          % (yade.config.version, LAWS[args.law], len(O.bodies),
             " ".join("%.6g" % b for b in box), args.tile, threads, O.dt, args.verlet_dist))
    print("scene built in %.2f s" % (time.perf_counter() - t0))

    t0 = time.perf_counter()
    O.run(args.warmup, True)
    n_warm = count_real()
    print("warm-up %d steps in %.2f s: %d real contacts (Z = %.3f), %d interactions"
          % (args.warmup, time.perf_counter() - t0, n_warm, 2.0 * n_warm / len(O.bodies),
             len(O.interactions)))
    sys.stdout.flush()

    coll = O.engines[1]
    coll()  # refresh bounds / potential pairs once, so timing starts from fresh Verlet lists
    coll_before = coll.numAction
    p0 = positions()
    ms = timed_runs(args.steps, args.reps)
    disp = sorted(displacements(p0, positions(), box))
    coll_runs = coll.numAction - coll_before
    n_end = count_real()
    n_int = len(O.interactions)
    rattlers = count_rattlers()
    stress = utils.getStress().diagonal()

    print("real contacts: %d after warm-up, %d at end (Z = %.3f); %d interactions incl. "
          "potential; %d rattlers" % (n_warm, n_end, 2.0 * n_end / len(O.bodies), n_int, rattlers))
    print("collider runs during timing: %d; stress diag %s" % (coll_runs, tuple(stress)))
    print("displacement over timed run: max %.3e, p99 %.3e, median %.3e (mm; mean radius %.3e)"
          % (disp[-1], disp[int(0.99 * (len(disp) - 1))], statistics.median(disp),
             sum(s[3] for s in spheres) / len(spheres)))

    print_result("yade", yade.config.version, LAWS[args.law], len(O.bodies), n_end, threads, O.dt, args, ms, disp,
                 n_contacts_warmup=n_warm, n_interactions=n_int, n_rattlers=rattlers,
                 displacement_median=statistics.median(disp), collider_runs_timed=coll_runs,
                 verlet_dist=args.verlet_dist, tile=args.tile, warmup=args.warmup)


main(sys.argv[1:])
