#!/usr/bin/python3
"""The time series of a tablet preparation, the paper's Figs. 2 and 3 kind: kinetic energy and
coordination number against the time since the start of a stage (log axes), for the stages given.

    /usr/bin/python3 scripts/plot_tablet.py TABLET_DIR [--stages 3_release 4a_relaxation ...]
                                            [--out doc/figures/tablet_series.png]

Reads series_<stage>.csv or series_<stage>.csv.gz (the Recorder's columns); `prepare` draws the
same figure of every stage into the tablet folder's stages.png. The coordination
plotted counts particle contacts only (the Recorder's); doc/validation.md gives the other counts.
"""
import argparse

from healdem.tablet import stages_figure


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("tablet")
    ap.add_argument("--stages", nargs="+", default=["3_release", "4a_relaxation", "4b_symmetric", "4c_x_fixed"])
    ap.add_argument("--out", default="doc/figures/tablet_series.png")
    a = ap.parse_args()
    stages_figure(a.tablet, a.out, a.stages)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
