# The 3D view of a healdem compression followed live from YADE, saved as PNG snapshots:
#     sleep 300 | xvfb-run -a -s "-screen 0 1024x768x24" yade scripts/yade/screenshot.py [--out DIR] [--n 125]
# (no -x: with -x the script ends before YADE pumps Qt events, the view never paints and
# SnapshotEngine times out; the sleep keeps YADE's shell on an open stdin; the script exits itself)
# (or plain `yade scripts/yade/screenshot.py` on a desktop). A makeCloud sample is packed and
# compressed with local healing (scripts/yade/heal_sample.py), then healdem.yade.attach drives the
# rest of the compression from O.engines while YADE's SnapshotEngine saves the view each
# iteration; healed particles are red. doc/yade.md shows the last snapshot.
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])))
import heal_sample  # noqa: E402

import healdem.yade as hy  # noqa: E402
from yade import O, SnapshotEngine, qt  # noqa: E402

ap = argparse.ArgumentParser(prog="yade -x screenshot.py")
ap.add_argument("--out", default="screenshot")
ap.add_argument("--n", type=int, default=125)
ap.add_argument("--strain", type=float, default=0.03)
args = ap.parse_args(sys.argv[1:])
os.makedirs(args.out, exist_ok=True)

heal_sample.make_sample(args.n, 1)
scene, rows = heal_sample.pack_and_compress(strain=args.strain)
O.bodies.clear()  # the cloud's bodies: to_yade makes spheres and wire walls of the packed sample
hy.to_yade(scene, O)
live = hy.attach(scene, O, steps=500)
O.engines = O.engines + [SnapshotEngine(fileBase=os.path.join(args.out, "view_"), iterPeriod=1, label="snap")]
v = qt.View()
v.ortho = False
v.viewDir = (-0.6, 1.0, -0.45)
v.upVector = (0, 0, 1)
v.center()
from yade import PyRunner  # noqa: E402


def finish():
    if O.iter >= 6:
        print("HEALDEM_SCREENSHOT", sorted(os.listdir(args.out)), "healed", int(scene.healed.sum()), "of", scene.n,
              flush=True)
        os._exit(0)  # leave YADE's shell (started without -x so that the viewer paints)


O.engines = O.engines + [PyRunner(command="finish()", iterPeriod=1)]
O.run()  # not waiting: the viewer paints (and SnapshotEngine saves) while YADE's shell idles
