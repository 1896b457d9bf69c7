#!/usr/bin/python3
"""Instruction counts of healdem steps under valgrind's callgrind, for comparing two builds
exactly (counts do not depend on the machine's load; doc/performance.md "What the run checks
cost"). Run as

    valgrind --tool=callgrind --callgrind-out-file=OUT /usr/bin/python3 scripts/bench/callgrind_step.py \\
        BUILD/python {periodic|walls} STEPS

then `callgrind_annotate --inclusive=yes OUT` and read Scene::runSteps and Collider::action.
Valgrind cannot run AVX-512 code: build with -DHEALDEM_NATIVE=OFF for it. The scene: the
reference packing, periodic (as in the benchmark), or inside six fixed walls 0.01 mm outside
its cell; 300 steps to settle (adopted overlaps, first build), then STEPS counted ones.
"""
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, sys.argv[1])
sys.path.insert(0, str(ROOT / "tests" / "python"))
import healdem  # noqa: E402
from scenes import engines, periodic_packing, read_packing  # noqa: E402

if sys.argv[2] == "periodic":
    s = periodic_packing(velocity=0.0, adopt=True)
else:
    pos, radii, box = read_packing()
    s = healdem.Scene()
    s.add_material(healdem.HealMat())
    s.add_spheres(pos, radii)
    s.set_box([-0.01] * 3, list(box + 0.01))
    s.engines = engines(adopt=True)
s.log = None
s.dt = 5e-6
s.run(300)
s.run(int(sys.argv[3]))
