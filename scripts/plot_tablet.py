#!/usr/bin/python3
"""The time series of a tablet preparation, the paper's Figs. 2 and 3 kind: kinetic energy and
coordination number against the time since the start of a stage (log axes), for the stages given.

    /usr/bin/python3 scripts/plot_tablet.py TABLET_DIR [--stages 3_release 4a_relaxation ...]
                                            [--out doc/figures/tablet_series.png]

Reads series_<stage>.csv or series_<stage>.csv.gz (the Recorder's columns). The coordination
plotted counts particle contacts only (the Recorder's); doc/validation.md gives the other counts.
"""
import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from healdem.io import atomic_path  # noqa: E402


def read(folder, stage):
    for name in (f"series_{stage}.csv", f"series_{stage}.csv.gz"):
        if (folder / name).exists():
            return pd.read_csv(folder / name)
    raise SystemExit(f"{folder} has no series for stage {stage}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("tablet")
    ap.add_argument("--stages", nargs="+", default=["3_release", "4a_relaxation", "4b_symmetric", "4c_x_fixed"])
    ap.add_argument("--out", default="doc/figures/tablet_series.png")
    a = ap.parse_args()
    folder = pathlib.Path(a.tablet)
    frames = [read(folder, s).assign(stage=s) for s in a.stages if any(folder.glob(f"series_{s}.csv*"))]
    data = pd.concat(frames)
    t0 = data["t"].iloc[0]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(9, 3.4))
    for stage, d in data.groupby("stage", sort=False):
        t = d["t"] - t0
        ax1.loglog(t, d["ekin_trans"] + d["ekin_rot"], lw=1, label=stage)
        ax2.semilogx(t, d["coordination"], lw=1, label=stage)
    ax1.set_xlabel("t since the start of the first stage [µs]")
    ax1.set_ylabel("kinetic energy [mg mm²/µs²]")
    ax2.set_xlabel("t since the start of the first stage [µs]")
    ax2.set_ylabel("coordination (particle contacts)")
    ax2.legend(fontsize=7)
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    with atomic_path(a.out) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
