# The 3D view of a healdem compression followed live from YADE, saved as a PNG:
#     xvfb-run -a -s "-screen 0 1024x768x24" yade -x scripts/yade/screenshot.py [--out DIR] [--n 125]
# (or `yade -x scripts/yade/screenshot.py` on a desktop). A makeCloud sample is packed and
# compressed with local healing (scripts/yade/heal_sample.py), then healdem.yade.attach drives the
# rest of the compression from O.engines, one YADE iteration (500 healdem steps) at a time;
# healed particles are red. A script run with -x ends before YADE's shell would pump Qt's
# events, so the script pumps them itself between iterations: only then does the view paint and
# can its snapshot be saved. doc/yade.md shows the picture.
import argparse
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])))
import heal_sample  # noqa: E402

import healdem.yade as hy  # noqa: E402
from PyQt5 import QtWidgets  # noqa: E402 (YADE 2023.02a on Debian: Qt 5)
from yade import O, qt  # noqa: E402

ap = argparse.ArgumentParser(prog="yade -x screenshot.py")
ap.add_argument("--out", default="screenshot")
ap.add_argument("--n", type=int, default=125)
ap.add_argument("--strain", type=float, default=0.03)
ap.add_argument("--frames", type=int, default=6, help="YADE iterations before the snapshot")
args = ap.parse_args(sys.argv[1:])
os.makedirs(args.out, exist_ok=True)

heal_sample.make_sample(args.n, 1)
scene, rows = heal_sample.pack_and_compress(strain=args.strain)
O.bodies.clear()  # the cloud's bodies: to_yade makes spheres and wire walls of the packed sample
hy.to_yade(scene, O)
live = hy.attach(scene, O, steps=500)
v = qt.View()
v.ortho = False
v.viewDir = (-0.6, 1.0, -0.45)
v.upVector = (0, 0, 1)
v.center()
app = QtWidgets.QApplication.instance()


def pump(seconds):
    """Let Qt paint the view (the shell that would do it does not run under -x)."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        app.processEvents()
        time.sleep(0.02)


for _ in range(args.frames):
    O.step()  # the PyRunner: 500 healdem steps, mirrored into O.bodies
    pump(0.3)
path = os.path.join(args.out, "yade_view.png")
v.saveSnapshot(path)
pump(1.0)
print("HEALDEM_SCREENSHOT", path, os.path.exists(path), "healed", int(scene.healed.sum()), "of", scene.n, flush=True)
