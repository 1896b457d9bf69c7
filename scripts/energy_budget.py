"""Where the walls' work goes: the paper-size tablet compressed with fast local healing (Fig. 8's
"fast" case: α = 0.9, 1/τD = 250, kSH = 5, τcos = 320) with the energy balance on (doc/energy.md).

    /usr/bin/python3 scripts/energy_budget.py [--tablet scripts/data/tablet_1728] [--threads 1]
    /usr/bin/python3 scripts/energy_budget.py --figure-only

Writes doc/results/energy_budget/: the results folder fast/ (resumable: rerun the command),
budget.csv (each term's share of the walls' work before and after the stress peak) and
budget.png. About 30 min on one core (the tracker runs the contacts one at a time, doc/energy.md).
"""
from __future__ import annotations

import argparse
import pathlib

import numpy as np
import pandas as pd

from healdem import compression, load_results
from healdem.io import atomic_path

ROOT = pathlib.Path(__file__).resolve().parents[1]
CASE = dict(healing="local", alpha=0.9, tau_d=0.004, k_sh=5.0, energy=True)
# The terms the walls' work (and healing) became, as W + H = ΔK + Δe_elastic + Σ d + residual.
TERMS = {"kinetic": "kinetic energy", "e_elastic": "stored in contacts", "d_damping": "background damping",
         "d_dashpot_n": "normal dashpots", "d_dashpot_t": "tangential dashpots", "d_plastic": "plastic hysteresis",
         "d_friction": "sliding friction", "healing": "healing (deeper adhesive wells)", "energy_residual": "residual"}


def terms(series: pd.DataFrame) -> pd.DataFrame:
    """Each term since the start, so that their sum is the walls' work."""
    first = series.iloc[0]
    kinetic = series.ekin_trans + series.ekin_rot
    out = pd.DataFrame({"strain": series.strain, "work_walls": series.work_walls,
                        "kinetic": kinetic - (first.ekin_trans + first.ekin_rot),
                        "e_elastic": series.e_elastic - first.e_elastic,
                        **{k: series[k] - first[k] for k in TERMS if k.startswith("d_")},
                        "healing": -(series.e_healing - first.e_healing),
                        "energy_residual": series.energy_residual - first.energy_residual})
    out["work_walls"] -= first.work_walls
    return out


def budget(series: pd.DataFrame, peak: int) -> pd.DataFrame:
    """Each term's share of the walls' work from the start to the peak and from the peak to the end."""
    t = terms(series)
    rows = []
    for name, a, b in (("start to peak", 0, peak), ("peak to end", peak, len(t) - 1)):
        d = t.iloc[b] - t.iloc[a]
        rows.append({"interval": name, "strain_from": t.strain.iloc[a], "strain_to": t.strain.iloc[b],
                     "work_walls": d.work_walls, **{k: d[k] / d.work_walls for k in TERMS}})
    return pd.DataFrame(rows)


def figure(series, table, summary):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = terms(series)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [1.6, 1]})
    shown = [k for k in TERMS if k != "energy_residual"]
    colors = plt.cm.tab10(np.arange(len(shown)))
    ax.plot(t.strain, t.work_walls * 1e6, "k", lw=2, label="work of the walls")
    for k, c in zip(shown, colors):
        ax.plot(t.strain, t[k] * 1e6, color=c, lw=1.2, label=TERMS[k])
    ax.axvline(summary["strain_at_peak"], color="0.3", ls="--", lw=1)
    ax.text(summary["strain_at_peak"], ax.get_ylim()[1] * 0.97, " peak", va="top", fontsize=8)
    ax.set_xlabel("strain ε")
    ax.set_ylabel("energy since the start [µJ]")
    ax.legend(fontsize=7, loc="upper left")
    y = np.arange(len(shown))
    for n, (row, hatch) in enumerate(zip(table.itertuples(), ("", "//"))):
        bx.barh(y + (n - 0.5) * 0.4, [getattr(row, k) for k in shown], height=0.4, color=colors, hatch=hatch,
                edgecolor="0.2", lw=0.4, label=row.interval)
    bx.set_yticks(y, [TERMS[k] for k in shown], fontsize=7)
    bx.invert_yaxis()
    bx.axvline(0, color="0.3", lw=0.6)
    bx.legend(fontsize=7)
    bx.set_xlabel("share of the walls' work (hatched: after the peak)", fontsize=8)
    worst = np.abs(series.energy_residual - series.energy_residual.iloc[0]).max() / t.work_walls.iloc[-1]
    fig.suptitle(f"N = {summary['n']}, fast local healing, τcos = 320 µs: the energy balance "
                 f"(residual at most {worst:.1e} of the walls' work)", fontsize=10)
    fig.tight_layout()
    return fig


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tablet", default=str(ROOT / "scripts/data/tablet_1728"))
    ap.add_argument("--out", default=str(ROOT / "doc/results/energy_budget"))
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--figure-only", action="store_true", help="only the table and figure, from the results folder")
    a = ap.parse_args()
    out = pathlib.Path(a.out)
    if a.figure_only:
        series, summary = load_results(out / "fast")
    else:
        series, summary = compression.compress(a.tablet, out / "fast", threads=a.threads, **CASE)
    peak = int(np.argmax(series.stress.to_numpy()))
    table = budget(series, peak)
    with atomic_path(out / "budget.csv") as tmp:
        table.to_csv(tmp, index=False, float_format="%.6g")
    fig = figure(series, table, summary)
    with atomic_path(out / "budget.png") as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    print(table.to_string(index=False, float_format=lambda x: f"{x:.4g}"))


if __name__ == "__main__":
    main()
