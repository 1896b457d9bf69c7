"""Strain-controlled unconfined uni-axial compression of a tablet (Herbst & Luding 2008 Sect. 3.2,
doc/design/PROTOCOL.md B), with or without self-healing.

    compress("tablet/", "run/", tau_cos=320, strain=0.05, healing="local", alpha=0.9, tau_d=0.004, k_sh=5)

The x walls move inward symmetrically, each by δw(t) = (A/2)(1 − cos(2π t/τcos)); the y and z
walls stay at the residual pressure p0. Strain ε = (L0 − Lx)/L0 (= 2 δw/L0), axial stress σ =
the mean of the two x walls' stresses, σ0 = k2/a0. Every `record_every` steps one row of
series.csv; the run stops at the first record with ε >= `strain`. A long compression saves a
checkpoint every `checkpoint_s` seconds of wall-clock into `<run>.partial/`; calling compress
again resumes it and gives the results of an uninterrupted run, bit for bit.
"""
from __future__ import annotations

import dataclasses
import json
import math
import pathlib
import shutil
import time

import numpy as np

from . import _healdem as hd
from . import measure
from .io import atomic_path
from .results import load_results, version, write_results
from .tablet import P, load_tablet, need

HEALING = ("none", "local", "preemptive")


@dataclasses.dataclass(frozen=True)
class CompressionParams:
    """Every parameter of a compression (units mm, mg, µs)."""

    tau_cos: float = P(320.0, "compression period τcos [µs] (the paper's quasi-static case)")
    a_cos: float = P(0.04, "amplitude A_cos of each x wall [mm]")
    strain: float = P(0.05, "stop at this strain [-]")
    healing: str = P("none", "none, local (the HealingEngine) or preemptive (every kc = kSH)")
    alpha: float = P(0.9, "detection sensitivity α [-]")
    tau_d: float = P(0.004, "detection interval τD [µs] (1/τD = 250)")
    k_sh: float = P(5.0, "healed adhesion kSH [mg/µs²]")
    dt: float = P(0.0, "time step [µs]; 0: the tablet's")
    record_every: int = P(1000, "steps between records")
    fit_fraction: float = P(0.4, "the elastic slope is fitted on 0 < ε <= fit_fraction ε_peak")

    def __post_init__(self):
        need(self, self.healing in HEALING, "healing", " or ".join(HEALING))
        for name in ("tau_cos", "a_cos", "strain"):
            need(self, math.isfinite(getattr(self, name)) and getattr(self, name) > 0, name, "> 0")
        need(self, math.isfinite(self.alpha), "alpha", "a finite number")
        need(self, math.isfinite(self.tau_d) and self.tau_d >= 0, "tau_d", ">= 0 µs (0: every step)")
        need(self, math.isfinite(self.k_sh) and self.k_sh >= 0, "k_sh", ">= 0 mg/µs²")
        need(self, math.isfinite(self.dt) and self.dt >= 0, "dt", ">= 0 µs (0: the tablet's)")
        need(self, isinstance(self.record_every, int) and self.record_every >= 1, "record_every", "an integer >= 1")
        need(self, 0 < self.fit_fraction <= 1, "fit_fraction", "0 < fit_fraction <= 1")


def _healing(s):
    return next((e for e in s.engines if isinstance(e, hd.HealingEngine)), None)


def setup(s: hd.Scene, p: CompressionParams, tablet: dict) -> dict:
    """The tablet made ready for the test: wall motions and pressures, the healing engine, dt.
    Returns the reference values (t0, L0, σ0, p0)."""
    t0 = s.time
    s.engines = [e for e in s.engines if not isinstance(e, hd.Recorder)]  # records come from here
    xm, xp = s.wall("x-"), s.wall("x+")
    ref = {"t0": t0, "step0": s.step, "L0": xp.position - xm.position, "sigma0": tablet["k2"] / tablet["radius_mean"],
           "p0": tablet["p0_ratio"] * tablet["ps"]}
    xm.set_motion(hd.Schedule.cosine(xm.position, p.a_cos, p.tau_cos, t0))
    xp.set_motion(hd.Schedule.cosine(xp.position, -p.a_cos, p.tau_cos, t0))
    for name in ("y-", "y+", "z-", "z+"):
        s.wall(name).set_pressure(hd.Schedule.constant(ref["p0"]))
    if p.healing != "none":
        k = next(i for i, e in enumerate(s.engines) if isinstance(e, hd.InteractionLoop))
        s.engines.insert(k + 1, hd.HealingEngine(alpha=p.alpha, tau_d=p.tau_d, k_sh=p.k_sh,
                                                 preemptive=p.healing == "preemptive"))
    if p.dt:
        s.dt = p.dt
    return ref


def record(s: hd.Scene, ref: dict) -> dict:
    """One row of the series: the state of the step's force evaluation."""
    xm, xp = s.wall("x-"), s.wall("x+")
    lx = xp.load_position - xm.load_position
    sigma = measure.wall_stress(s, "x-", "x+")
    c_all, _, _ = measure.coordination(s)
    h = _healing(s)
    fractions = s.healed_fractions()
    return {"t": s.time - s.dt - ref["t0"], "step": s.step, "strain": (ref["L0"] - lx) / ref["L0"], "stress": sigma,
            "stress_over_sigma0": sigma / ref["sigma0"], "stress_y": measure.wall_stress(s, "y-", "y+"),
            "stress_z": measure.wall_stress(s, "z-", "z+"), "kinetic_energy": measure.kinetic_energy(s),
            "coordination": c_all, "volume_fraction": measure.volume_fraction(s), "x_minus": xm.load_position,
            "x_plus": xp.load_position, "lx": lx, "ly": s.box_length(1), "lz": s.box_length(2),
            "contacts": s.n_contacts, "healing_events": h.events if h else 0,
            "detections": h.detections if h else 0, "healed_particles": int(s.healed.sum()),
            "healed_one": fractions["one"], "healed_two": fractions["two"]}


def summarize(series, p: CompressionParams, ref: dict) -> dict:
    """σmax/σ0, ε at the peak, the elastic slope ∂σ/∂ε (least squares with intercept on
    0 < ε <= fit_fraction ε_peak), ξmax (healed fraction at the peak), healing events."""
    peak = int(np.argmax(series["stress"].to_numpy()))
    eps_peak = float(series["strain"].iloc[peak])
    window = series[(series["strain"] > 0) & (series["strain"] <= p.fit_fraction * eps_peak)]
    slope = float(np.polyfit(window["strain"], window["stress"], 1)[0]) if len(window) >= 3 else float("nan")
    return {"sigma_max_over_sigma0": float(series["stress_over_sigma0"].iloc[peak]), "sigma_max": float(
        series["stress"].iloc[peak]), "strain_at_peak": eps_peak, "elastic_slope": slope,
        "elastic_fit_window": [0.0, p.fit_fraction * eps_peak], "elastic_fit_points": len(window),
        "xi_max": float(series["healed_one"].iloc[peak]), "healing_events": int(series["healing_events"].iloc[-1]),
        "detections": int(series["detections"].iloc[-1]), "healed_particles": int(series["healed_particles"].iloc[-1]),
        "sigma0": ref["sigma0"], "L0": ref["L0"]}


def figure(series, title):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.plot(series["strain"], series["stress_over_sigma0"], lw=1.2)
    ax.set_xlabel("strain ε")
    ax.set_ylabel("axial stress σ/σ0")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def compress(tablet, out, threads: int = 1, progress: bool = True, checkpoint_s: float = 300, **params):
    """Compress the tablet in folder `tablet` into the results folder `out` (resumed from
    `<out>.partial/` if a run was interrupted); returns (series DataFrame, summary dict)."""
    import pandas as pd

    p = CompressionParams(**params)
    out = pathlib.Path(out)
    if (out / "summary.json").exists():
        series, summary = load_results(out)
        if summary["params"]["compression"] == dataclasses.asdict(p):
            return series, summary
        raise ValueError(f"{out} holds a compression with other parameters; give another --out")
    s, tablet_params = load_tablet(tablet)
    work = out.with_name(out.name + ".partial")
    work.mkdir(parents=True, exist_ok=True)
    state_path, rows_path, info_path = work / "checkpoint.hdem", work / "rows.csv", work / "progress.json"
    if info_path.exists():
        info = json.loads(info_path.read_text())
        if info["params"] != dataclasses.asdict(p):
            raise ValueError(f"{work} holds an interrupted compression with other parameters; remove it or "
                             "give the same parameters to resume it")
    else:
        info = None
    if info is not None and state_path.exists():
        s = hd.Scene.load(str(state_path))
        rows = [r for r in pd.read_csv(rows_path, float_precision="round_trip").to_dict("records")
                if r["step"] <= s.step]  # rows of the state's steps (a kill may leave newer ones)
        ref = info["ref"]
    else:
        ref = setup(s, p, tablet_params)
        rows = []
        info = {"params": dataclasses.asdict(p), "ref": ref, "wall_clock_s": 0.0}
    s.log = None
    s.threads = threads
    start_step = s.step
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=p.strain, desc=f"compress ({p.healing})", mininterval=2.0,
                   bar_format="{desc}: {percentage:3.0f}%|{bar}| ε = {n:.4f}/{total} [{elapsed}<{remaining}{postfix}]")
    clock = {"saved": time.monotonic(), "start": time.monotonic()}

    def check():
        row = record(s, ref)
        rows.append(row)
        now = time.monotonic()
        if bar is not None:
            bar.set_postfix_str(f"σ/σ0 = {row['stress_over_sigma0']:.4g}, healed {row['healed_particles']}, "
                                f"{(s.step - start_step) / max(now - clock['start'], 1e-9):.0f} steps/s", refresh=False)
            bar.update(max(0.0, min(row["strain"], p.strain)) - bar.n)
        if now - clock["saved"] >= checkpoint_s:
            info["wall_clock_s"] += now - clock["saved"]
            clock["saved"] = now
            # The rows first: a kill between the two writes leaves rows beyond the state, which a
            # resume drops, never a state beyond the rows.
            with atomic_path(rows_path) as tmp:
                pd.DataFrame(rows).to_csv(tmp, index=False, float_format="%.17g")
            s.save(str(state_path))
            with atomic_path(info_path) as tmp:
                tmp.write_text(json.dumps(info, indent=2) + "\n")
        return row["strain"] >= p.strain

    try:
        s.run(until=check, check_every=p.record_every, progress=False)
    finally:
        if bar is not None:
            bar.close()
    info["wall_clock_s"] += time.monotonic() - clock["saved"]
    series = pd.DataFrame(rows)
    summary = summarize(series, p, ref)
    steps = s.step - ref["step0"]
    summary.update(steps=steps, wall_clock_s=info["wall_clock_s"], version=version(), n=s.n,
                   ms_per_step=1e3 * info["wall_clock_s"] / max(steps, 1))
    title = (f"N = {s.n}, τcos = {p.tau_cos:g}, healing {p.healing}"
             + (f" (α = {p.alpha:g}, 1/τD = {1 / p.tau_d:g}, kSH = {p.k_sh:g})" if p.healing == "local" else ""))
    params = {"compression": dataclasses.asdict(p), "tablet": tablet_params, "tablet_folder": str(tablet),
              "threads": threads}
    write_results(out, params, series, summary, figure(series, title))
    shutil.rmtree(work, ignore_errors=True)
    return series, summary
