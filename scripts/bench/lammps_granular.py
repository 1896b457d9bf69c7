"""LAMMPS half of the side-by-side DEM performance benchmark (static periodic packing).

Twin of ``yade_luding.py``: loads the reference packing
(``scripts/data/packing_1728_periodic.txt``, see the README.md there), optionally
tiles it K x K x K, writes a LAMMPS data file and input script into a temporary folder, runs
Debian's ``lmp`` on it (optionally under ``mpirun -np R``), warms up, then times ``reps`` runs
of ``steps`` steps and prints one JSON object as the very last line of stdout.

Install (Debian bookworm; ``lammps`` depends on libopenmpi3 and mpi-default-bin, so Open MPI's
``mpirun``, used for ``--ranks > 1``, comes with it)::

    apt-get update && apt-get install -y lammps    # gives /usr/bin/lmp

Debian's package 20220106.git7586adbb6a is the stable release "29 Sep 2021 - Update 2" (the
string the log and the JSON ``version`` show; ``package`` holds the Debian version).

Usage (run from the repository root; this script is plain Python, it starts lmp itself)::

    /usr/bin/python3 scripts/bench/lammps_granular.py
    /usr/bin/python3 scripts/bench/lammps_granular.py --ranks 2
    /usr/bin/python3 scripts/bench/lammps_granular.py --tile 2 --steps 2000 --reps 1
    /usr/bin/python3 scripts/bench/lammps_granular.py --law granular

Options: ``--packing PATH``, ``--tile K`` (1), ``--law gran|granular`` (gran),
``--dt`` (5e-6), ``--warmup`` (2000), ``--steps`` (20000), ``--reps`` (3), ``--ranks R`` (1),
``--kn`` (2.5 = Luding k1; 5 = k2), ``--skin-factor`` (0.2, neighbour skin / mean radius),
``--newton on|off`` (off), ``--lmp`` (lmp), ``--keep`` (keep the temporary folder and print
its path). With ``--ranks R > 1`` the command is ``mpirun -np R [--allow-run-as-root when
root] --oversubscribe lmp ...``; ``OMP_NUM_THREADS=1`` is set for lmp in every case.

Units: ``units si`` with the packing's numbers exactly as given. Newton's equations are
scale-free, so any consistent unit system gives the same dynamics as YADE run with the same
numbers: the packing file says "mm" but YADE itself has no units, and its (mm, density 2)
numbers are simply used as numbers. Read ``units si`` therefore as "length = the packing's
length unit, mass = density x length^3, time chosen so that k = force/length"; in those
units the mean particle mass is 4/3 pi 0.00502^3 x 2 = 1.06e-6, the contact stiffness is
k = 2.5..5, and with dt = 5e-6 a contact duration pi sqrt(m_eff / kn) = 1.45e-3 (two mean
spheres, kn = 2.5) takes ~290 steps, exactly as in the YADE run. (LAMMPS' ``lj`` units would work
equally well; ``si`` just avoids any hidden scaling.)

Model (the LAMMPS counterpart of the paper's Luding law; LAMMPS has no plastic k1/k2 law):

* ``gran`` (default): ``pair_style gran/hooke/history kn kt gamma_n gamma_t mu 1``:
  F_n = kn delta - m_eff gamma_n v_n, F_t = -(kt xi + m_eff gamma_t v_t) with Coulomb cap
  mu F_n. kn = ``--kn`` (2.5 = Luding k1, the loading stiffness YADE's freshly created
  contacts use; 5 = k2 as an option), kt = 1 (Luding ks), mu = 1. Luding's viscosity G0 = 5e-5
  is an absolute coefficient (force / velocity) in normal and tangential direction; LAMMPS
  multiplies gamma by m_eff, so gamma_n = gamma_t = G0 / m_eff with m_eff = m/2 of two
  mean-size spheres (gamma ~94 per time unit; damping ratio 0.022, restitution ~0.93).
* ``granular``: ``pair_style granular`` with ``pair_coeff * * hooke kn G0 tangential
  linear_history kt 1 mu damping velocity``: the same spring constants; ``damping velocity``
  makes the normal viscosity exactly G0 (not scaled by mass), and the tangential one is
  x_gamma_t x G0 = G0, as in YADE's Luding law.
* ``fix nve/sphere``, no gravity, periodic box, ``comm_modify vel yes``,
  ``neighbor (skin-factor x mean radius) bin`` (0.2 x 0.005 = 1e-3 here, ~10 % of a mean
  diameter), ``neigh_modify delay 0 every 1 check yes``. ``newton off`` as in LAMMPS's own
  granular examples (``--newton on`` to compare).

The packing file has no contact history, so contacts are recreated fresh (shear springs
zero) and the normal force is kn x overlap; with kn = 2.5 the pressure comes out ~2.5 like
YADE's fresh Luding contacts (the packing was saved at 2 on Luding's unloading branch).
Warm-up absorbs the transient. The packing must stay static: the script reports the kinetic
energy after warm-up and at the end, and the displacement of every particle over the timed
runs (``max_displacement`` is usually a rattler; ``displacement_median`` shows the packing).

Timing: LAMMPS's own "Loop time of X on P procs for N steps" of each timed ``run N``
(setup and neighbour build at the start of each run are outside it). Thermo output is only
at the first and last step of each run and holds cheap quantities; contacts are counted in
separate ``run 0`` (after warm-up and at the end) with ``compute contact/atom`` (pairs with
r < r_i + r_j, each counted by both partners, summed and halved). ``neigh_builds_timed`` is
the number of neighbour-list rebuilds inside the timed runs: 0 for short runs, a handful
(mostly in the first rep) over 3 x 20000 steps, from rattlers that wander farther than
skin/2 (~5e-4) in their cages; each rebuild costs about one step, so they are negligible.

Machine sharing: on a 2-core machine any other busy process makes the 2-rank figure
collapse (ranks wait for each other; 0.14 became 0.18-0.6 ms/step while a compiler ran),
and the 1-rank one drift by ~25 %; check the load (``uptime``) and rerun when in doubt.
A plain ``lmp`` (1 rank) still starts an Open MPI singleton ``orted``; that is harmless.

JSON fields as ``yade_luding.py``: ``threads`` = MPI ranks; ``n_contacts`` = contacts after
the timed runs (``n_contacts_warmup`` after warm-up); ``ms_per_step`` one value per rep;
``ns_per_contact_step`` = median ms/step / n_contacts. Keys beyond those are diagnostics.
"""

import argparse
import math
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from packing import add_run_options, print_result, read_packing, tile_packing  # noqa: E402  (shared with the other scripts)


# Paper's Luding parameters (see the packing README); LAMMPS uses k1 or k2 as kn.
LUDING = dict(k1=2.5, k2=5.0, ks=1.0, G0=5e-5, mu=1.0, density=2.0)

LAWS = {"gran": "pair gran/hooke/history",
        "granular": "pair granular hooke + linear_history"}


def parse_args(argv):
    p = argparse.ArgumentParser(prog="python3 lammps_granular.py",
                                description="LAMMPS static-packing benchmark (see docstring).")
    add_run_options(p)
    p.add_argument("--law", choices=sorted(LAWS), default="gran")
    p.add_argument("--ranks", type=int, default=1, help="MPI ranks (mpirun -np R if R > 1)")
    p.add_argument("--kn", type=float, default=LUDING["k1"],
                   help="normal stiffness (2.5 = Luding k1, 5 = k2)")
    p.add_argument("--skin-factor", type=float, default=0.2,
                   help="neighbour skin as a multiple of the mean radius")
    p.add_argument("--newton", choices=["on", "off"], default="off")
    p.add_argument("--lmp", default="lmp", help="LAMMPS executable")
    p.add_argument("--keep", action="store_true", help="keep the temporary folder")
    return p.parse_args(argv)


def write_data(path, box, spheres, density):
    """LAMMPS data file, atom_style sphere: id type diameter density x y z."""
    with open(path, "w") as f:
        f.write("LAMMPS data file: reference packing, %d spheres\n\n" % len(spheres))
        f.write("%d atoms\n1 atom types\n\n" % len(spheres))
        for lo_hi, edge in zip(("x", "y", "z"), box):
            f.write("0 %.15g %slo %shi\n" % (edge, lo_hi, lo_hi))
        f.write("\nAtoms # sphere\n\n")
        for i, (x, y, z, r) in enumerate(spheres):
            f.write("%d 1 %.15g %.15g %.15g %.15g %.15g\n" % (i + 1, 2 * r, density, x, y, z))


def mean_pair_mass(spheres, density):
    """m_eff = m/2 for two spheres of the mean radius."""
    r_mean = sum(s[3] for s in spheres) / len(spheres)
    return 0.5 * 4.0 / 3.0 * math.pi * r_mean ** 3 * density


def pair_commands(law, kn, m_eff):
    kt, g0, mu = LUDING["ks"], LUDING["G0"], LUDING["mu"]
    if law == "gran":
        gamma = g0 / m_eff                     # LAMMPS multiplies gamma by m_eff
        return ["pair_style gran/hooke/history %.10g %.10g %.10g %.10g %.10g 1"
                % (kn, kt, gamma, gamma, mu),
                "pair_coeff * *"]
    return ["pair_style granular",
            "pair_coeff * * hooke %.10g %.10g tangential linear_history %.10g 1.0 %.10g "
            "damping velocity" % (kn, g0, kt, mu)]


def write_input(path, args, skin, m_eff):
    """Input script: warm-up, contact count, `reps` timed runs, contact count, dump."""
    # thermo_modify settings are reset by every thermo_style, so they travel with it
    style = "thermo_style custom step ke c_erot press pxx pyy pzz"
    modify = "\nthermo_modify norm no flush yes"
    thermo_cheap = style + modify
    thermo_count = style + " c_ncsum c_nrat c_kecon" + modify
    lines = [
        "units si",
        "atom_style sphere",
        "dimension 3",
        "boundary p p p",
        "newton %s" % args.newton,
        "comm_modify vel yes",
        "read_data data.lmp",
        "neighbor %.10g bin" % skin,
        "neigh_modify delay 0 every 1 check yes",
    ] + pair_commands(args.law, args.kn, m_eff) + [
        "fix integ all nve/sphere",
        "timestep %.10g" % args.dt,
        "compute erot all erotate/sphere",
        "compute ncon all contact/atom",
        "compute ncsum all reduce sum c_ncon",
        "variable rattler atom c_ncon==0",
        "compute nrat all reduce sum v_rattler",
        "compute keatom all ke/atom",
        "variable kecon atom c_keatom*(c_ncon>0)",
        "compute kecon all reduce sum v_kecon",      # KE of particles with contacts
        thermo_cheap,
        "thermo %d" % max(args.warmup, 1),
        'print "BENCH warmup"',
        "run %d" % args.warmup,
        thermo_count,
        'print "BENCH count_warmup"',
        "run 0 post no",
        "compute dsp all displace/atom",     # reference positions = now
        thermo_cheap,
        "thermo %d" % args.steps,
    ]
    for rep in range(args.reps):
        lines += ['print "BENCH rep %d"' % (rep + 1), "run %d" % args.steps]
    lines += [
        thermo_count,
        "dump disp all custom 1 disp.txt id c_dsp[4]",   # written once, by the run 0
        "dump_modify disp sort id",
        'print "BENCH count_end"',
        "run 0 post no",
    ]
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def lmp_command(args):
    cmd = [args.lmp, "-in", "in.bench", "-log", "log.lammps", "-screen", "none", "-nocite"]
    if args.ranks > 1:
        mpi = ["mpirun", "-np", str(args.ranks)]
        if os.geteuid() == 0:
            mpi.append("--allow-run-as-root")
        cmd = mpi + ["--oversubscribe"] + cmd
    return cmd


def run_lammps(cmd, workdir):
    env = dict(os.environ, OMP_NUM_THREADS="1")
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=workdir, env=env, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, universal_newlines=True)
    wall = time.perf_counter() - t0
    log_path = os.path.join(workdir, "log.lammps")
    log = open(log_path).read() if os.path.exists(log_path) else ""
    if proc.returncode != 0 or "ERROR" in log:
        err = [l for l in log.splitlines() if "ERROR" in l or "WARNING" in l]
        sys.stderr.write("lmp failed (rc %d): %s\n%s\n--- lmp output tail ---\n%s\n"
                         % (proc.returncode, " ".join(cmd), "\n".join(err),
                            proc.stdout[-3000:]))
        sys.exit(1)
    return log, wall


LOOP_RE = re.compile(r"Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms")


def parse_sections(log):
    """Split the log at our 'BENCH <label>' prints; per section collect loop time, neighbour
    builds, the pair-time share and the thermo rows (lists of floats, header names)."""
    sections, cur = {}, None
    header = None
    for line in log.splitlines():
        if line.startswith("BENCH "):
            cur = line[6:].strip()
            sections[cur] = {"thermo": []}
            header = None
            continue
        if cur is None:
            continue
        sec = sections[cur]
        words = line.split()
        m = LOOP_RE.search(line)
        if m:
            sec.update(loop_s=float(m.group(1)), procs=int(m.group(2)),
                       steps=int(m.group(3)), atoms=int(m.group(4)))
            header = None
        elif line.startswith("Neighbor list builds"):
            sec["neigh_builds"] = int(words[-1])
        elif line.startswith("Dangerous builds"):
            sec["dangerous_builds"] = int(words[-1])
        elif words[:1] == ["Pair"] and "|" in line:
            sec["pair_pct"] = float(words[-1])
        elif words[:1] == ["Step"]:
            header = words
        elif header and len(words) == len(header):
            try:
                sec["thermo"].append(dict(zip(header, (float(w) for w in words))))
            except ValueError:
                header = None
    return sections


def lammps_version(log):
    m = re.search(r"^LAMMPS \(([^)]*)\)", log, re.M)
    return m.group(1) if m else "unknown"


def read_displacements(path):
    """Sorted displacement magnitudes from the one-snapshot dump 'id c_dsp[4]'."""
    with open(path) as f:
        lines = f.read().splitlines()
    start = next(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS")) + 1
    return sorted(float(l.split()[1]) for l in lines[start:] if l.strip())


def debian_version(package="lammps"):
    try:
        out = subprocess.run(["dpkg-query", "-W", "-f=${Version}", package],
                             stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                             universal_newlines=True)
        return out.stdout.strip() or None
    except OSError:
        return None


def main(argv):
    args = parse_args(argv)
    box, spheres = tile_packing(*read_packing(args.packing), args.tile)
    r_mean = sum(s[3] for s in spheres) / len(spheres)
    skin = args.skin_factor * r_mean
    m_eff = mean_pair_mass(spheres, LUDING["density"])
    workdir = tempfile.mkdtemp(prefix="lammps_granular_")
    write_data(os.path.join(workdir, "data.lmp"), box, spheres, LUDING["density"])
    write_input(os.path.join(workdir, "in.bench"), args, skin, m_eff)
    cmd = lmp_command(args)
    print("LAMMPS (%s), law %s, %d particles, box %s, tile %d, ranks %d, dt %g, kn %g, "
          "skin %g, newton %s" % (args.lmp, LAWS[args.law], len(spheres),
                                  " ".join("%.6g" % b for b in box), args.tile, args.ranks,
                                  args.dt, args.kn, skin, args.newton))
    print("running: (cd %s && %s)" % (workdir, " ".join(cmd)))
    sys.stdout.flush()

    log, wall = run_lammps(cmd, workdir)
    sec = parse_sections(log)
    version = lammps_version(log)
    warm = sec["warmup"]["thermo"][-1]
    cnt_w, cnt_e = sec["count_warmup"]["thermo"][-1], sec["count_end"]["thermo"][-1]
    n_warm, n_end = int(round(cnt_w["c_ncsum"] / 2)), int(round(cnt_e["c_ncsum"] / 2))
    reps = [sec["rep %d" % (i + 1)] for i in range(args.reps)]
    ms = [r["loop_s"] / r["steps"] * 1e3 for r in reps]
    neigh_timed = sum(r.get("neigh_builds", 0) for r in reps)
    dangerous = sum(r.get("dangerous_builds", 0) for r in reps)
    end = reps[-1]["thermo"][-1]
    disp = read_displacements(os.path.join(workdir, "disp.txt"))
    print("LAMMPS %s, %d procs, lmp wall %.2f s in total" % (version, reps[0]["procs"], wall))
    print("warm-up %d steps in %.2f s: %d contacts (Z = %.3f), KE %.3e (%.3e without "
          "rattlers), pressure %.4f"
          % (args.warmup, sec["warmup"]["loop_s"], n_warm, 2.0 * n_warm / len(spheres),
             warm["KinEng"], cnt_w["c_kecon"], warm["Press"]))
    for i, (r, m) in enumerate(zip(reps, ms)):
        print("rep %d: %.4f ms/step  (%d steps in %.3f s, pair %.1f %%, %d neighbour builds)"
              % (i + 1, m, r["steps"], r["loop_s"], r.get("pair_pct", float("nan")),
                 r.get("neigh_builds", 0)))
    print("contacts: %d after warm-up, %d at end (Z = %.3f); %d rattlers"
          % (n_warm, n_end, 2.0 * n_end / len(spheres), int(cnt_e["c_nrat"])))
    print("end: KE %.3e (%.3e without rattlers), rotational KE %.3e, pressure %.4f "
          "(pxx %.4f pyy %.4f pzz %.4f)" % (end["KinEng"], cnt_e["c_kecon"], end["c_erot"],
                                           end["Press"], end["Pxx"], end["Pyy"], end["Pzz"]))
    print("neighbour builds during timing: %d (dangerous %d)" % (neigh_timed, dangerous))
    print("displacement over timed run: max %.3e, p99 %.3e, median %.3e (mean radius %.3e)"
          % (disp[-1], disp[int(0.99 * (len(disp) - 1))], statistics.median(disp), r_mean))
    if args.keep:
        print("kept %s" % workdir)
    else:
        shutil.rmtree(workdir, ignore_errors=True)

    print_result("lammps", version, LAWS[args.law], len(spheres), n_end, reps[0]["procs"], args.dt, args, ms, disp,
                 package=debian_version(), n_contacts_warmup=n_warm, n_rattlers=int(cnt_e["c_nrat"]),
                 displacement_median=statistics.median(disp), neigh_builds_timed=neigh_timed,
                 kinetic_energy_warmup=warm["KinEng"], kinetic_energy_end=end["KinEng"],
                 kinetic_energy_end_no_rattlers=cnt_e["c_kecon"], pressure_end=end["Press"], kn=args.kn,
                 skin=skin, newton=args.newton, ranks=args.ranks, tile=args.tile, warmup=args.warmup)


if __name__ == "__main__":
    main(sys.argv[1:])
