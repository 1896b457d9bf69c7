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
import math
import pathlib
import shutil
import sys
import time

import numpy as np

from . import _healdem as hd
from . import measure, parameters
from .io import atomic_path, exclusive, lock_beside, write_json
from .results import check_writable, is_results, load_results, read_json, version, write_results
from . import tablet as tablet_module
from .tablet import P, T, load_tablet, need, need_types, run_options, tablet_identity

HEALING = ("none", "local", "preemptive")
# Fields added since results were first written, with the value that gives the earlier behaviour:
# a folder written before a field existed is the same run as one with that value.
ADDED = {"energy": False, "dt_tc": 0.0}


def identity(params: dict) -> dict:
    """`params` (a CompressionParams as a dict) without the fields of ADDED at their earlier value."""
    return tablet_module.identity_params(params, ADDED)


@dataclasses.dataclass(frozen=True)
class CompressionParams:
    """Every parameter of a compression (units mm, mg, µs)."""

    tau_cos: float = P(320.0, "compression period τcos [µs] (the paper's quasi-static case)")
    a_cos: float = P(0.04, "amplitude A_cos of each x wall [mm]")
    strain: float = P(0.05, "stop at this strain [-]")
    healing: str = P("none", "none, local (the HealingEngine) or preemptive (every kc = kSH)")
    alpha: float = T("HealingEngine", "alpha", "detection sensitivity α [-]")
    tau_d: float = T("HealingEngine", "tau_d", "detection interval τD [µs] (1/τD = 250)")
    k_sh: float = T("HealingEngine", "k_sh", "healed adhesion kSH [mg/µs²]")
    dt: float = P(0.0, "time step [µs]; 0: the tablet's (or dt_tc's)")
    dt_tc: float = P(0.0, "time step as a fraction of the contact duration tc [-] (0.05: Δt = tc/20; tc = π √(m12/k2) "
                          "of the lightest pair, Scene.time_step); 0: dt")
    record_every: int = P(1000, "steps between records")
    energy: bool = P(False, "the energy balance's columns in series.csv (an EnergyTracker; doc/energy.md)")
    fit_fraction: float = P(0.4, "the elastic slope is fitted on 0 < ε <= fit_fraction ε_peak")

    def __post_init__(self):
        need_types(self)
        need(self, self.healing in HEALING, "healing", " or ".join(HEALING))
        for name in ("tau_cos", "a_cos", "strain"):
            need(self, math.isfinite(getattr(self, name)) and getattr(self, name) > 0, name, "> 0")
        need(self, math.isfinite(self.alpha), "alpha", "a finite number")
        need(self, math.isfinite(self.tau_d) and self.tau_d >= 0, "tau_d", ">= 0 µs (0: every step)")
        need(self, math.isfinite(self.k_sh) and self.k_sh >= 0, "k_sh", ">= 0 mg/µs²")
        need(self, math.isfinite(self.dt) and self.dt >= 0, "dt", ">= 0 µs (0: the tablet's)")
        need(self, math.isfinite(self.dt_tc) and 0 <= self.dt_tc <= 1, "dt_tc", "0 <= dt_tc <= 1 (0: dt)")
        need(self, not (self.dt and self.dt_tc), "dt_tc", f"0 when dt is given (dt = {self.dt!r} µs): one of the two")
        need(self, isinstance(self.record_every, int) and self.record_every >= 1, "record_every", "an integer >= 1")
        need(self, 0 < self.fit_fraction <= 1, "fit_fraction", "0 < fit_fraction <= 1")


def run_dt(p: CompressionParams, tablet_dt: float, tc: float) -> float:
    """The Δt [µs] a compression runs at: `dt`, else `dt_tc` × tc, else the tablet's."""
    return p.dt or p.dt_tc * tc or tablet_dt


def _healing(s):
    return next((e for e in s.engines if isinstance(e, hd.HealingEngine)), None)


def setup(s: hd.Scene, p: CompressionParams, tablet: dict) -> dict:
    """The tablet made ready for the test: wall motions and pressures, the healing engine, dt.
    Returns the reference values (t0, L0, σ0, p0)."""
    t0 = s.time
    # Records come from here, and an energy balance (energy=True) starts with the compression.
    s.engines = [e for e in s.engines if not isinstance(e, (hd.Recorder, hd.EnergyTracker))]
    xm, xp = s.wall("x-"), s.wall("x+")
    ref = {"t0": t0, "step0": s.step, "L0": xp.position - xm.position, "sigma0": tablet["k2"] / tablet["radius_mean"],
           "p0": tablet["p0_ratio"] * tablet["ps"]}
    xm.set_motion(hd.Schedule.cosine(xm.position, p.a_cos, p.tau_cos, t0))
    xp.set_motion(hd.Schedule.cosine(xp.position, -p.a_cos, p.tau_cos, t0))
    for name in ("y-", "y+", "z-", "z+"):
        s.wall(name).set_pressure(hd.Schedule.constant(ref["p0"]))
    if p.healing != "none":
        k = next(i for i, e in enumerate(s.engines) if isinstance(e, hd.InteractionLoop))
        s.engines.insert(k + 1, hd.HealingEngine(preemptive=p.healing == "preemptive", **{
            n: getattr(p, n) for n in parameters.names("HealingEngine") if n != "preemptive"}))
    if p.energy:
        k = next(i for i, e in enumerate(s.engines) if isinstance(e, hd.NewtonIntegrator))
        s.engines.insert(k + 1, hd.EnergyTracker())
    s.dt = run_dt(p, s.dt, s.time_step()["tc"] if p.dt_tc else 0.0)
    return ref


def record(s: hd.Scene, ref: dict) -> dict:
    """One row of the series: the state of the step's force evaluation."""
    # Every length from the walls' positions when the step's forces were computed (the instant of
    # the stresses), not after they moved.
    xm, xp = s.wall("x-"), s.wall("x+")
    lx = xp.load_position - xm.load_position
    ly = s.wall("y+").load_position - s.wall("y-").load_position
    lz = s.wall("z+").load_position - s.wall("z-").load_position
    sigma = measure.wall_stress(s, "x-", "x+")
    c_all, _, _ = measure.coordination(s)
    h = _healing(s)
    fractions = s.healed_fractions()
    row = {"t": s.time - s.dt - ref["t0"], "step": s.step, "strain": (ref["L0"] - lx) / ref["L0"], "stress": sigma,
           "stress_over_sigma0": sigma / ref["sigma0"], "stress_y": measure.wall_stress(s, "y-", "y+"),
           "stress_z": measure.wall_stress(s, "z-", "z+"), "kinetic_energy": measure.kinetic_energy(s),
           "coordination": c_all, "volume_fraction": float(np.sum(4 / 3 * np.pi * s.radius**3) / (lx * ly * lz)),
           "x_minus": xm.load_position, "x_plus": xp.load_position, "lx": lx, "ly": ly, "lz": lz,
           "contacts": s.n_contacts, "healing_events": h.events if h else 0,
           "detections": h.detections if h else 0, "healed_particles": int(s.healed.sum()),
           "healed_one": fractions["one"], "healed_two": fractions["two"]}
    for e in s.engines:  # the energy balance (energy=True), doc/energy.md
        if isinstance(e, hd.EnergyTracker):
            row.update(e.totals())
    return row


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


CASES = {"none": "no healing", "local": "local healing", "preemptive": "pre-emptive healing"}


def title(p: CompressionParams, n: int) -> str:
    """The run as the command line names it, with its parameters and their units."""
    words = [f"N = {n}", f"τcos = {p.tau_cos:g} µs", f"healing {p.healing}"]
    if p.healing == "local":
        rate = "every step" if p.tau_d == 0 else f"τD = {p.tau_d:g} µs"
        words.append(f"α = {p.alpha:g}, {rate}, kSH = {p.k_sh:g} mg/µs²")
    elif p.healing == "preemptive":
        words.append(f"kSH = {p.k_sh:g} mg/µs²")
    return ", ".join(words)


def figure(series, summary, p: CompressionParams, n: int):
    """σ/σ0 against ε, the peak marked, σ0 and the run's parameters in the title."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.4, 3.8))
    ax.plot(series["strain"], series["stress_over_sigma0"], lw=1.2, label=CASES[p.healing])
    eps, peak = summary["strain_at_peak"], summary["sigma_max_over_sigma0"]
    ax.plot([eps], [peak], "o", ms=5, label=f"peak σmax/σ0 = {peak:.4g} at ε = {eps:.4f}")
    ax.set_xlabel("strain ε [-]")
    ax.set_ylabel(f"axial stress σ/σ0 [-] (σ0 = k2/a0 = {summary['sigma0']:g} GPa)")
    ax.set_title(title(p, n), fontsize=8)
    ax.set_xlim(left=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def _check_run(s, ref, p: CompressionParams) -> list[str]:
    """What the compression can reach and resolve, refused before anything is written; returns
    the warnings of the run's start (a coarse dt, a coarsely resolved adhesive branch)."""
    reachable = 2 * p.a_cos / ref["L0"]  # the cosine motion's furthest point: each wall in by a_cos
    if p.strain >= reachable:
        raise ValueError(f"strain = {p.strain:g} is invalid: the cosine motion of amplitude a_cos = {p.a_cos:g} mm "
                         f"reaches at most 2 a_cos / L0 = {reachable:.4g} on this tablet (L0 = {ref['L0']:.4g} mm); "
                         "give a smaller strain or a larger a_cos")
    ts = s.time_step()
    if s.dt > ts["dt_stable"] and p.dt_tc:
        limit = ts["dt_stable"] / ts["tc"]
        raise ValueError(f"dt_tc = {p.dt_tc:g} is invalid: it gives dt = {s.dt:g} µs, above this tablet's stability "
                         f"bound {ts['dt_stable']:.4g} µs = {limit:.3g} tc (set by {ts['stiffest']}); give dt_tc < "
                         f"{limit:.3g} (0.05 is the fast preset's)")
    if s.dt > ts["dt_stable"]:
        raise ValueError(f"dt = {s.dt:g} µs is invalid: above this tablet's stability bound {ts['dt_stable']:.4g} µs "
                         f"(set by {ts['stiffest']}); give dt <= {ts['dt_recommended']:.3g} µs (the recommended), "
                         "or 0 for the tablet's own")
    # What else the run would refuse: the healing engine's parameters, the walls, a dt above the
    # contact network's own bound, which is below the one-contact bound (doc/stability.md).
    log, s.log = s.log, None
    s.start()
    s.log = log
    return tablet_module.start_warnings(s)


def _run_info(work: pathlib.Path):
    info_path = work / "progress.json"
    return read_json(info_path) if info_path.exists() else None


def compress(tablet, out, threads: int = 1, progress: bool = True, checkpoint_s: float = 300, vtk_every: int = 0,
             **params):
    """Compress the tablet in folder `tablet` into the results folder `out` (resumed from
    `<out>.partial/` if a run was interrupted); returns (series DataFrame, summary dict with the
    run's parameters under 'params'), the same whether it ran now or was done before.

    threads [-], checkpoint_s [s of wall clock; 0: at every record] and vtk_every [steps; 0: none;
    VTK snapshots in <out>/vtk/, healdem.vtk] do not change the result. Ctrl-C (KeyboardInterrupt)
    keeps everything up to the record it stopped at.

    Everything is checked before the first byte is written (parameters, the tablet, what the
    motion can reach, dt, the folders); a results folder or partial run made from another tablet
    or with other parameters is refused, never reported or continued.

    One process at a time writes a results folder: a second compress into the same `out` while
    one runs is refused at once, naming the other's pid (the lock `.<out>.lock` beside it)."""
    CompressionParams(**params)  # the cheap checks first: a refused call makes no folder
    run_options(threads, checkpoint_s)
    out = pathlib.Path(out)
    if not is_results(out):
        check_writable(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with exclusive(lock_beside(out), f"results folder {out}"):
        return _compress(tablet, out, threads, progress, checkpoint_s, vtk_every, **params)


def _compress(tablet, out, threads, progress, checkpoint_s, vtk_every, **params):
    """compress's body, run while it holds the results folder's lock."""
    import pandas as pd

    p = CompressionParams(**params)
    run_options(threads, checkpoint_s)
    if not tablet_module._integer(vtk_every) or vtk_every < 0:
        raise ValueError(f"vtk_every = {vtk_every!r} is invalid: must be an integer >= 0 steps (0: no snapshots)")
    out = pathlib.Path(out)
    work = out.with_name(out.name + ".partial")
    s, tablet_params = load_tablet(tablet)
    ident = tablet_identity(tablet)
    mine = dataclasses.asdict(p)
    if is_results(out):
        series, summary = load_results(out)
        theirs = summary["params"]
        if identity(theirs.get("compression") or {}) != identity(mine):
            diff = tablet_module.param_differences(theirs.get("compression") or {}, mine, ADDED)
            raise ValueError(f"{out} holds a compression with other parameters (theirs, these): {diff}; "
                             "give another --out")
        if theirs.get("tablet_sha256") is None:
            raise ValueError(f"{out} holds a compression that does not record its tablet's content (an older "
                             "healdem's): it cannot be told apart from one of another tablet; give another --out")
        if theirs.get("tablet_sha256") != ident["sha256"]:
            raise ValueError(f"{out} holds a compression of another tablet ({theirs.get('tablet_folder')}, "
                             f"content SHA-256 {str(theirs.get('tablet_sha256'))[:12]}...), not of {ident['folder']}; "
                             "give another --out")
        return series, summary
    check_writable(out)
    check_writable(work, ours=lambda d: (d / "progress.json").exists(), what="partial run folder")
    ref = setup(s, p, tablet_params)
    warnings = _check_run(s, ref, p)
    state_path, rows_path = work / "checkpoint.hdem", work / "rows.csv"
    info = _run_info(work)
    same = info is not None and identity(info["params"]) == identity(mine)
    if info is not None and (not same or info.get("tablet_sha256") != ident["sha256"]):
        what = (f"other parameters (theirs, these): {tablet_module.param_differences(info['params'], mine, ADDED)}"
                if not same else f"another tablet ({info.get('tablet_folder')})")
        raise ValueError(f"{work} holds an interrupted compression with {what}; remove it or give the same "
                         "tablet and parameters to resume it")
    log = []

    def say(line):
        log.append(f"{time.strftime('%Y-%m-%d %H:%M:%S')} {line}")

    if info is not None and state_path.exists():
        s = hd.Scene.load(str(state_path))
        rows = [r for r in pd.read_csv(rows_path, float_precision="round_trip").to_dict("records")
                if r["step"] <= s.step]  # rows of the state's steps (a kill may leave newer ones)
        ref = info["ref"]
        log = info.get("log", [])
        say(f"resumed at step {s.step - ref['step0']}, strain {rows[-1]['strain'] if rows else 0:.5f}")
    else:
        rows = []
        info = {"params": mine, "tablet_sha256": ident["sha256"], "tablet_folder": ident["folder"], "ref": ref,
                "wall_clock_s": 0.0, "finished": False}
        say(f"started: {title(p, s.n)}; tablet {ident['folder']} (SHA-256 {ident['sha256'][:12]}...); "
            f"healdem {version()}, {threads} thread(s)")
    for w in warnings:  # in log.txt, and on the terminal of a run that shows its progress
        say(w)
        if progress:
            print(f"healdem: {w}", file=sys.stderr)
    info["log"] = log

    def save_info():
        write_json(work / "progress.json", info)

    def claim():
        # progress.json before anything else: it marks the folder as this run's (a kill before
        # the first state leaves a folder a resume recognises, and starts afresh from).
        if not (work / "progress.json").exists():
            work.mkdir(parents=True, exist_ok=True)
            save_info()

    def checkpoint():
        claim()
        # The rows first: a kill between the two writes leaves rows beyond the state, which a
        # resume drops, never a state beyond the rows.
        with atomic_path(rows_path) as tmp:
            pd.DataFrame(rows).to_csv(tmp, index=False, float_format="%.17g")
        s.save(str(state_path))
        info["steps_done"] = s.step - ref["step0"]  # for a sweep's time left
        save_info()

    vtk = None
    if vtk_every:
        from .vtk import VtkRecorder

        vtk = VtkRecorder(work / "vtk", every=vtk_every)
    if not info["finished"]:
        if vtk is not None and not rows:
            claim()
            vtk.start(s)  # the initial state
        try:
            _run(s, p, ref, rows, info, threads, progress, checkpoint_s, checkpoint, vtk)
        except KeyboardInterrupt:
            # Ctrl-C stops the run at a record boundary (Python sees signals only in the until
            # callback): the state is that record's; the row taken now is the one the callback
            # would have taken, so the resumed run is the uninterrupted one.
            if not rows or rows[-1]["step"] != s.step:
                rows.append(record(s, ref))
            say(f"interrupted at strain {rows[-1]['strain']:.5f}")
            checkpoint()
            raise
        if vtk is not None:
            vtk.snapshot(s)
        say(f"ended at strain {rows[-1]['strain']:.5f}, step {s.step - ref['step0']}, "
            f"{info['wall_clock_s']:.0f} s of wall clock in all")
        info["finished"] = True
        checkpoint()  # the run is kept before anything is made of it
    series = pd.DataFrame(rows)
    summary = summarize(series, p, ref)
    steps = s.step - ref["step0"]
    summary.update(steps=steps, time_step=s.dt, wall_clock_s=info["wall_clock_s"], version=version(), n=s.n,
                   ms_per_step=1e3 * info["wall_clock_s"] / max(steps, 1))
    if not math.isfinite(summary["elastic_slope"]):
        say(f"warning: no elastic slope: {summary['elastic_fit_points']} records below "
            f"{p.fit_fraction:g} of the peak strain (at least 3 are needed); give a smaller record_every")
    fig = None
    try:  # a figure can never cost the run
        fig = figure(series, summary, p, s.n)
    except Exception as e:  # noqa: BLE001
        say(f"warning: stress_strain.png not drawn: {type(e).__name__}: {e}")
    params = {"compression": mine, "tablet": tablet_params, "tablet_folder": ident["folder"],
              "tablet_sha256": ident["sha256"], "threads": threads}
    try:
        write_results(out, params, series, summary, fig, log="\n".join(log) + "\n",
                      folders=[work / "vtk"] if (work / "vtk").is_dir() else [])
    finally:
        if fig is not None:  # pyplot keeps every figure until closed: a sweep worker's would pile up
            import matplotlib.pyplot as plt

            plt.close(fig)
    shutil.rmtree(work, ignore_errors=True)
    return load_results(out)


def _run(s, p, ref, rows, info, threads, progress, checkpoint_s, checkpoint, vtk=None):
    """Step until the first record at ε >= p.strain (or the walls' turning point, which the
    reachable-strain check keeps beyond it), checkpointing every checkpoint_s."""
    s.log = None
    s.threads = threads
    start_step = s.step
    turn = ref["t0"] + p.tau_cos / 2
    bar = None
    if progress:
        from tqdm import tqdm

        resumed = f" (resumed at ε = {rows[-1]['strain']:.4f})" if rows else ""
        bar = tqdm(total=p.strain, desc=f"compress ({p.healing}){resumed}", mininterval=2.0,
                   initial=max(0.0, min(rows[-1]["strain"], p.strain)) if rows else 0.0,
                   bar_format="{desc}: {percentage:3.0f}%|{bar}| ε = {n:.4f}/{total} [{elapsed}<{remaining}{postfix}]")
    clock = {"saved": time.monotonic(), "start": time.monotonic()}
    if rows and (rows[-1]["strain"] >= p.strain or s.time >= turn):
        # Checkpointed at its last record, then killed before it was marked finished: nothing to
        # step (stepping on would add a record the uninterrupted run does not have).
        if bar is not None:
            bar.close()
        return

    def check():
        row = record(s, ref)
        rows.append(row)
        if vtk is not None:
            vtk(s)
        now = time.monotonic()
        if bar is not None:
            bar.set_postfix_str(f"σ/σ0 = {row['stress_over_sigma0']:.4g}, healed {row['healed_particles']}, "
                                f"{(s.step - start_step) / max(now - clock['start'], 1e-9):.0f} steps/s", refresh=False)
            bar.update(max(0.0, min(row["strain"], p.strain)) - bar.n)
        if now - clock["saved"] >= checkpoint_s:
            info["wall_clock_s"] += now - clock["saved"]
            clock["saved"] = now
            checkpoint()
        return row["strain"] >= p.strain or s.time >= turn

    try:
        s.run(until=check, check_every=p.record_every, progress=False)
    finally:
        # Also on Ctrl-C: the checkpoint saved on the way out keeps the time run since the last one.
        info["wall_clock_s"] += time.monotonic() - clock["saved"]
        if bar is not None:
            bar.close()
