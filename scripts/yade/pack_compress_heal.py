# A healdem compression with local self-healing on a sample made by YADE's packing generator:
#     yade scripts/yade/pack_compress_heal.py [--n 125] [--strain 0.03] [--out pack_compress_heal]
#     yade -n -x scripts/yade/pack_compress_heal.py ...      (no GUI, exit at the end)
# makeCloud (SI) -> healdem.yade.from_yade -> pressure packing, relaxation and a uni-axial
# compression in healdem (mm, mg, µs) -> yade.plot data (σ/σ0, ε, healed particles) and a
# matplotlib figure in --out -> the final state written into O.bodies (healed particles red,
# b.kc in N/m), so the 3D view (yade.qt.View()) and yade.export show the healed sample.
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])))  # under yade, the script's folder
import heal_sample  # noqa: E402

import healdem.yade as hy  # noqa: E402
from yade import O, plot  # noqa: E402

ap = argparse.ArgumentParser(prog="yade pack_compress_heal.py")
ap.add_argument("--n", type=int, default=125, help="spheres asked from makeCloud")
ap.add_argument("--seed", type=int, default=1)
ap.add_argument("--strain", type=float, default=0.03, help="final strain [-]")
ap.add_argument("--tau-cos", type=float, default=32.0, help="compression period [µs]")
ap.add_argument("--pack-time", type=float, default=4.0, help="packing at 1e10 Pa (10 healdem) [µs]")
ap.add_argument("--out", default="pack_compress_heal", help="folder of the figure and the data")
args = ap.parse_args(sys.argv[1:])

n = heal_sample.make_sample(args.n, args.seed)
scene, rows = heal_sample.pack_and_compress(tau_cos=args.tau_cos, strain=args.strain, pack_time=args.pack_time)
for r in rows:
    plot.addData(strain=r["strain"], stress=r["stress_over_sigma0"], healed=r["healed_particles"])
plot.plots = {"strain": ("stress",), "strain ": ("healed",)}
os.makedirs(args.out, exist_ok=True)
plot.saveDataTxt(os.path.join(args.out, "series.txt"))
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

fig, ax = plt.subplots(figsize=(5, 3.6))
ax.plot(plot.data["strain"], plot.data["stress"])
ax.set_xlabel("strain ε")
ax.set_ylabel("σ/σ0")
ax.set_title(f"makeCloud sample, N = {scene.n}, local healing", fontsize=9)
ax2 = ax.twinx()
ax2.plot(plot.data["strain"], plot.data["healed"], color="C3", lw=0.8)
ax2.set_ylabel(f"healed particles (of N = {scene.n})", color="C3")
# Both axes start at zero, so their zeros are one line: σ/σ0 up to its maximum, the healed count
# up to N (every particle healed), and the x axis at ε = 0. Were σ/σ0 ever negative (tension),
# both axes would start below zero in the same proportion, so that the zeros still align.
# The right axis has no grid of its own.
top = 1.05 * max(max(plot.data["stress"]), 0) or 1.0
bottom = min(min(plot.data["stress"]), 0)
ax.set_xlim(left=0)
ax.set_ylim(bottom, top)
ax2.set_ylim(scene.n * bottom / top, scene.n)
ax2.grid(False)
fig.tight_layout()
fig.savefig(os.path.join(args.out, "stress_strain.png"), dpi=110)
axes = "stress_axis=%g,%g healed_axis=%g,%g" % (*ax.get_ylim(), *ax2.get_ylim())
hy.to_yade(scene, O)  # the final state into O.bodies: positions, radii, colours, b.kc, b.healed
healed = sum(b.healed for b in hy.spheres_of(O))
print("HEALDEM_PACK_COMPRESS n=%d steps=%d sigma_max/sigma0=%.6g healed=%d strain=%.4f %s"
      % (n, scene.step, max(plot.data["stress"]), healed, rows[-1]["strain"], axes))
