"""A small tablet compressed with local healing, snapshots written by healdem.vtk every
--every steps, and doc/figures/vtk_tablet.png drawn from the last snapshot files (matplotlib):

    /usr/bin/python3 scripts/vtk_tablet_picture.py [--n 343] [--out out/vtk_tablet]

ParaView: open <out>/vtk/series.pvd (particles: Glyph, sphere, scale by radius; colour by healed;
the walls_<k>.vtp box: Representation Wireframe or colour by stress).
"""
import argparse
import pathlib

import numpy as np

from healdem import compression, tablet, vtk
from healdem.io import atomic_path

ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
ap.add_argument("--n", type=int, default=343)
ap.add_argument("--out", default="out/vtk_tablet")
ap.add_argument("--every", type=int, default=20000)
ap.add_argument("--figure", default=str(pathlib.Path(__file__).resolve().parents[1] / "doc" / "figures" / "vtk_tablet.png"))
args = ap.parse_args()
out = pathlib.Path(args.out)
try:
    s, params = tablet.load_tablet(out / "tablet")
except ValueError:
    tablet.prepare(out / "tablet", n=args.n, t0=2.5, tr1=10.0, tr2=2.5, tr3=2.5, progress=False)
    s, params = tablet.load_tablet(out / "tablet")
p = compression.CompressionParams(healing="local", tau_cos=32.0, strain=0.05)
ref = compression.setup(s, p, params)
s.log = None
rec = vtk.VtkRecorder(out / "vtk", every=args.every, resume=False)
rec.start(s)  # snapshot 0: the state the compression starts from
state = {}


def until():
    rec(s)
    state["row"] = compression.record(s, ref)
    return state["row"]["strain"] >= p.strain


s.run(until=until, check_every=1000)
rec.snapshot(s)
last = rec.snapshots[-1]["files"]["particles"]
part = vtk.read_vtp(out / "vtk" / last)

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

x = part["Points"]
healed = part["healed"] == 1
fig = plt.figure(figsize=(6, 5))
ax = fig.add_subplot(projection="3d")
order = np.argsort(x[:, 1])  # far first
size = (part["radius"] / part["radius"].max()) ** 2 * 60
colors = np.where(healed[order, None], [[0.9, 0.15, 0.1, 1]], [[0.55, 0.65, 0.85, 0.9]])
ax.scatter(x[order, 0], x[order, 1], x[order, 2], s=size[order], c=colors, depthshade=True, edgecolors="k",
           linewidths=0.2)
ax.set_xlabel("x [mm] (compressed)")
ax.set_ylabel("y [mm]")
ax.set_zlabel("z [mm]")
ax.set_box_aspect(np.ptp(x, axis=0))
ax.set_title(f"{last}: N = {len(x)}, ε = {state['row']['strain']:.3f}, {healed.sum()} healed (red)", fontsize=9)
with atomic_path(args.figure) as tmp:
    fig.savefig(tmp, dpi=110, format="png")
print("figure", args.figure, "snapshots", len(rec.snapshots), "healed", int(healed.sum()))
