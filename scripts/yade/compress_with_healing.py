# A compression with local self-healing from inside YADE:
#     yade -n -x scripts/yade/compress_with_healing.py [--tablet DIR] [--out RUN] [--n 216] [--tau-cos 32]
# It loads the tablet of DIR (or prepares a small one there), compresses it with local healing
# (alpha = 0.9, 1/tau_D = 250, kSH = 5) and prints the summary; YADE's O stays available, e.g.
# for yade.plot. healdem works in mm, mg, µs (YADE in SI): doc/protocol.md.
import argparse
import sys

import healdem
from healdem import compression, tablet

ap = argparse.ArgumentParser(prog="yade -n -x compress_with_healing.py")
ap.add_argument("--tablet", default="tablet_yade", help="tablet folder (prepared there if missing)")
ap.add_argument("--out", default="run_yade_local", help="results folder")
ap.add_argument("--n", type=int, default=216, help="particles of a tablet prepared here")
ap.add_argument("--tau-cos", type=float, default=32.0, help="compression period [µs]")
ap.add_argument("--strain", type=float, default=0.05, help="final strain")
args = ap.parse_args(sys.argv[1:])

try:
    tablet.load_tablet(args.tablet)
except ValueError:  # none there yet: a small, shortly relaxed one (doc/protocol.md "The main job")
    tablet.prepare(args.tablet, n=args.n, t0=2.5, tr1=10.0, tr2=2.5, tr3=2.5, progress=False)
series, summary = compression.compress(args.tablet, args.out, healing="local", tau_cos=args.tau_cos,
                                       strain=args.strain, progress=False)
print("HEALDEM_YADE_COMPRESSION sigma_max/sigma0=%.6g strain_at_peak=%.4f healing_events=%d steps=%d yade_O.dt=%g"
      % (summary["sigma_max_over_sigma0"], summary["strain_at_peak"], summary["healing_events"], summary["steps"],
         O.dt))  # noqa: F821 (YADE's O)
