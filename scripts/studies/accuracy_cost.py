#!/usr/bin/python3
"""What accuracy costs in time: each economy alone against the paper's settings, for the Fig. 8
no-healing and fast-healing compressions of the paper-size tablet, with the scatter over three
independently prepared tablets (seeds 1, 2, 3) as the yardstick (doc/accuracy-cost.md).

    /usr/bin/python3 scripts/studies/accuracy_cost.py [--work DIR] [--out doc/results/accuracy_cost]
        [--parts ref,dt,tau_cos,seeds,noise,combos,n,relax] [--n 4096] [--workers 2] [--report-only]

Parts (each one sweep, healdem.sweep, in WORK/<part>/; a rerun skips what is done and resumes
what was interrupted, so Ctrl-C and a later rerun lose nothing):
  ref      the reference: scripts/data/tablet_1728 (seed 1, the paper's protocol), τcos = 320, Δt = 5e-6
  dt       Δt = tc/50, tc/20, tc/10 and half the one-contact stability bound (tc and the bound from the
           tablet; a packing's own bound is lower, doc/stability.md)
  tau_cos  τcos = 160, 80, 32, 8 µs
  seeds    the reference settings on the seed 2 and seed 3 tablets: the scatter
  noise    the reference with Δt × (1 ± 1e-6): the same tablet and, but for rounding, the same
           physics; how far the trajectories part is the noise floor of any one run (the
           systematic error of an economy shows only above it)
  combos   the best economies together on the seed 1 tablet: Δt = tc/20 with τcos = 160, 80, 32 µs,
           Δt = dt_stable/2 with τcos = 80 µs
  n        N = 216, 512, 1000, 1728, 4096, prepared by the sweep with the relaxation stopped when
           quiet (relax_quiet = 1e-22), seed 1
  n_speed  no runs: the CPU ms/step of part n's tablets, each alone in a fresh process (the cost
           of another N; run it with nothing else running)
  relax    the N = 1728 tablet of part n (prepared in WORK/relax/ where part n has not) branched after
           its release with relax_quiet = 1e-20 and 1e-24 (tablet.branch): the quiet threshold's effect
  records  no runs: the reference's series read every 2, 5 and 10 records (what the recording
           interval changes; records do not change the dynamics)
The report is written from whatever is done, in WORK and in OUT: the runs that landed in OUT's
table before are kept where WORK lacks them (a lost or new work folder loses nothing committed),
so a study can go on in a fresh WORK with only what is missing (--n for part n's sizes). It is
OUT/accuracy_cost.csv (one row per run: its economy, metrics, errors against the reference, cost
and wall clock), OUT/accuracy_cost.md (the same as a markdown table), OUT/pareto.png (error
against cost, log axes, with the Pareto fronts), OUT/summary.json (the scatter, the noise floor,
the yardstick, the cheapest settings that keep the errors under 1 %, 5 %, 10 % and within the
yardstick, how the cost grows with N, the cost of the paper's studies per preset) and
OUT/sweeps/ (each part's sweep table). The whole study is about 9
core-hours on the 2-core VM; `--smoke` runs every part at toy size in a minute (for the tests).
"""
import argparse
import functools
import json
import math
import os
import pathlib
import statistics
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))
import healdem  # noqa: E402
from fig8 import CASES as FIG8, FIXED  # noqa: E402
from healdem import compression, sweep, tablet  # noqa: E402
from healdem.io import atomic_path, write_json  # noqa: E402

CASES = {name: {**FIXED, **FIG8[name][0]} for name in ("none", "fast")}
METRICS = ["sigma_max_over_sigma0", "strain_at_peak", "elastic_slope", "xi_max", "healing_events"]
TABLET_METRICS = ["volume_fraction", "coordination", "L0"]
EXTENSIVE = ["healing_events"]  # per particle against another N's reference
PARTS = ["ref", "dt", "tau_cos", "seeds", "noise", "combos", "n", "n_speed", "relax", "records"]
NOT_ECONOMIES = ["ref", "seeds", "noise"]  # the yardsticks


class Setup:
    """The study's sizes: the paper's, or toy ones (--smoke)."""

    def __init__(self, smoke, work, n=None):
        self.smoke = smoke
        self.work = pathlib.Path(work)
        if smoke:
            short = dict(t_max1=3.0, t_max2=3.0, t0=1.0, tr1=2.0, tr2=0.5, tr3=0.5)
            self.prepare = dict(n=64, **short)
            self.seed_tablets = {s: self.work / "tablets" / f"seed{s}" for s in (1, 2, 3)}
            for s, folder in self.seed_tablets.items():
                tablet.prepare(folder, progress=False, **self.prepare, seed=s)
            self.compression = dict(tau_cos=8.0, strain=0.01)
            self.tau_cos = [4.0]
            self.n, self.relax_n = [27, 64], 64
            self.quiet, self.quiets = 1e-20, [1e-18]
            self.combos = [(20, 2.0)]
        else:
            self.prepare = {}
            self.seed_tablets = {1: ROOT / "scripts/data/tablet_1728", 2: ROOT / "scripts/data/tablet_1728_seed2",
                                 3: ROOT / "scripts/data/tablet_1728_seed3"}
            self.compression = {}
            self.tau_cos = [160.0, 80.0, 32.0, 8.0]
            self.n, self.relax_n = [216, 512, 1000, 1728, 4096], 1728
            self.quiet, self.quiets = 1e-22, [1e-20, 1e-24]
            self.combos = [(20, 160.0), (20, 80.0), (20, 32.0), ("stable/2", 80.0)]  # (Δt as tc/k or dt_stable/2, τcos)
        if n is not None:  # part n for these N only (the others landed before, or are not wanted)
            self.n = n

    def n_prepare(self, **more):
        """The preparation of part n's tablets (and of part relax's source, which must be the same)."""
        return {**self.prepare, "seed": 1, "relax_quiet": self.quiet, **more}

    def runs(self, **change):
        return [{**CASES[c], **self.compression, **change} for c in CASES]


@functools.lru_cache(maxsize=None)  # a tablet loaded once, however many parts and the report ask
def time_scales(folder):
    """tc, the stability bound and the tablet's dt [µs] for the fast-healing compression (its
    stiffest reachable branch includes the healed adhesion)."""
    s, params = tablet.load_tablet(folder)
    p = compression.CompressionParams(**{k: v for k, v in CASES["fast"].items()})
    compression.setup(s, p, params)
    ts = s.time_step()
    return {"tc": ts["tc"], "dt_stable": ts["dt_stable"], "dt": s.dt}


def combo_dt(ts, what):
    """Δt [µs] of a combination: tc/k for a number k, or half the one-contact bound."""
    return round(0.5 * ts["dt_stable"] if what == "stable/2" else ts["tc"] / what, 9)


def _sweep(part, su, runs, workers, **where):
    return sweep.run(su.work / part, runs=runs, workers=workers, **where)


def _case_of(row):
    return "none" if row["healing"] == "none" else "fast"


def run_parts(su, parts, workers):
    """Run (or resume) the parts' sweeps; the report reads their tables from disk."""
    ref_tablet = su.seed_tablets[1]
    if "ref" in parts:
        _sweep("ref", su, su.runs(), workers, tablet=ref_tablet)
    if "dt" in parts:
        ts = time_scales(ref_tablet)
        # Half the one-contact bound at most: a packing's own bound is lower (doc/stability.md).
        dts = sorted({round(ts["tc"] / k, 9) for k in (50, 20, 10)} | {round(0.5 * ts["dt_stable"], 9)})
        dts = [d for d in dts if d <= 0.5 * ts["dt_stable"] and d > ts["dt"]]
        _sweep("dt", su, [r for d in dts for r in su.runs(dt=d)], workers, tablet=ref_tablet)
    if "tau_cos" in parts:
        _sweep("tau_cos", su, [r for t in su.tau_cos for r in su.runs(tau_cos=t)], workers, tablet=ref_tablet)
    if "seeds" in parts:
        for s in (2, 3):
            _sweep(f"seed{s}", su, su.runs(), workers, tablet=su.seed_tablets[s])
    if "noise" in parts:
        ts = time_scales(ref_tablet)
        _sweep("noise", su, [r for e in (1e-6, -1e-6) for r in su.runs(dt=ts["dt"] * (1 + e))], workers,
               tablet=ref_tablet)
    if "combos" in parts:
        ts = time_scales(ref_tablet)
        _sweep("combos", su, [r for d, t in su.combos for r in su.runs(dt=combo_dt(ts, d), tau_cos=t)], workers,
               tablet=ref_tablet)
    if "n" in parts:
        runs = [{**r, "n": n} for n in su.n for r in su.runs()]
        _sweep("n", su, runs, workers, prepare=su.n_prepare())
    if "n_speed" in parts:
        measure_n_speed(su, **(dict(rounds=1, steps=200, warmup=20) if su.smoke else {}))
    if "relax" in parts:
        base = _relax_base(su)
        for q in su.quiets:
            folder = su.work / "relax" / "tablets" / f"relax_quiet={q:g}"
            tablet.prepare(folder, progress=not su.smoke, **tablet.branch(base, folder, relax_quiet=q))
            _sweep(f"relax/q={q:g}", su, su.runs(), workers, tablet=folder)


N_SPEED = "n_speed.json"  # part n_speed's measurement, in WORK/n/


def measure_n_speed(su, rounds=3, steps=20000, warmup=1000):
    """Part n_speed: the CPU ms/step of each of part n's tablets and of the reference tablet, the
    fast-healing compression from its start, each in a fresh process (scripts/bench/skin_cost.py's
    worker at the default skin), interleaved over `rounds`, the median; run with nothing else
    running. The cost of another N is then the steps at these speeds, not the runs' wall clocks."""
    tablets = {"reference": su.seed_tablets[1]}
    for n in su.n:
        try:
            tablets[str(n)] = _n_tablet(su, n)
        except ValueError:
            continue
    worker = ROOT / "scripts" / "bench" / "skin_cost.py"
    env = {**os.environ, "PYTHONPATH": str(pathlib.Path(healdem.__file__).parents[1])}  # this study's engine
    times = {k: [] for k in tablets}
    for _ in range(rounds):
        for k, folder in tablets.items():
            out = subprocess.run([sys.executable, str(worker), str(folder), "--worker", "0.2", "--steps", str(steps),
                                  "--warmup", str(warmup)], capture_output=True, text=True, check=True, env=env)
            times[k].append(json.loads(out.stdout.strip().splitlines()[-1])["ms_per_step"])
    write_json(su.work / "n" / N_SPEED, {"ms_per_step": {k: statistics.median(v) for k, v in times.items()},
                                         "rounds_ms": times, "steps": steps, "warmup": warmup,
                                         "healdem": compression.version()})


def speed_measurements(*paths):
    """Part n_speed's measurements in the files that exist: a work folder's (one measurement) or
    a report's (OUT/n_speed.json: every measurement it merged), in order, each once."""
    out = []
    for path in paths:
        if pathlib.Path(path).exists():
            record = json.loads(pathlib.Path(path).read_text())
            out += [m for m in record.get("measurements", [record]) if m not in out]
    return out


def relative_speeds(measurements):
    """Per N (a string), its ms/step over the reference tablet's measured in the same run (so
    measurements of other days combine); a later measurement of an N wins."""
    rel = {}
    for m in measurements:
        ms = m["ms_per_step"]
        rel.update({n: v / ms["reference"] for n, v in ms.items() if n != "reference"})
    return rel


def _relax_base(su):
    """Part relax's source tablet: part n's N = 1728 one, or, where part n has not prepared it in
    this work folder (its runs landed from another), the same preparation in WORK/relax/tablets/."""
    n = su.relax_n
    try:
        return _n_tablet(su, n)
    except ValueError:
        folder = su.work / "relax" / "tablets" / f"n={n}_relax_quiet={su.quiet:g}"
        tablet.prepare(folder, progress=not su.smoke, **su.n_prepare(n=n))
        return folder


def _n_tablet(su, n):
    """Part n's tablet folder of N = n (prepared by its sweep: WORK/n/sweep.json names it)."""
    plan = su.work / "n" / "sweep.json"
    folders = [r["tablet"] for r in json.loads(plan.read_text()) if r["params"].get("n") == n] if plan.exists() else []
    if not folders or not (pathlib.Path(folders[0]) / "tablet.hdem").exists():
        raise ValueError(f"part relax needs part n's N = {n} tablet: run part n first")
    return pathlib.Path(folders[0])


def tablet_row(folder):
    """ν, C and L0 of a tablet (its last stage) and the preparation's wall clock [s]."""
    import pandas as pd

    st = pd.read_csv(pathlib.Path(folder) / "stages.csv")
    last = st.iloc[-1]
    n = json.loads((pathlib.Path(folder) / "params.json").read_text())["params"]["n"]
    return {"n": n, "volume_fraction": last["volume_fraction"], "coordination": last["coordination"], "L0": last["lx"],
            "prep_wall_clock_s": float(st["wall_clock_s"].sum()), "prep_steps": int(st["stage_steps"].sum())}


def collect(su):
    """Every finished run of every part as one DataFrame, from the sweep tables on disk."""
    import pandas as pd

    rows = []

    def add(part, folder, economy, column, tab, **extra):
        if not (folder / "sweep.csv").exists():
            return
        t = healdem.load_sweep(folder)
        tab_info = tablet_row(tab)
        for _, r in t[t["status"] == "done"].iterrows():
            rows.append({"part": part, "economy": economy,
                         "value": column(r) if callable(column) else r[column] if column in r else
                         extra.get("value", float("nan")),
                         "case": _case_of(r), **{m: r[m] for m in METRICS}, **tab_info, "steps": r["steps"],
                         "wall_clock_s": r["wall_clock_s"], "version": r["version"], **extra})

    w = su.work
    add("ref", w / "ref", "reference", "dt", tab=su.seed_tablets[1], value=0)
    add("dt", w / "dt", "Δt [µs]", "dt", tab=su.seed_tablets[1])
    add("tau_cos", w / "tau_cos", "τcos [µs]", "tau_cos", tab=su.seed_tablets[1])
    for s in (2, 3):
        add("seeds", w / f"seed{s}", "seed", "seed", tab=su.seed_tablets[s], value=s)
    ts = time_scales(su.seed_tablets[1])
    add("noise", w / "noise", "Δt / Δt_ref − 1", lambda r: f"{r['dt'] / ts['dt'] - 1:+.0e}", tab=su.seed_tablets[1])
    add("combos", w / "combos", "Δt, τcos [µs]", lambda r: f"tc/{ts['tc'] / r['dt']:.3g}, {r['tau_cos']:g}",
        tab=su.seed_tablets[1])
    if (w / "n" / "sweep.csv").exists():
        for n in su.n:
            try:
                folder = _n_tablet(su, n)
            except ValueError:
                continue
            t = healdem.load_sweep(w / "n")
            for _, r in t[(t["status"] == "done") & (t["n"] == n)].iterrows():
                rows.append({"part": "n", "economy": "N", "value": n, "case": _case_of(r),
                             **{m: r[m] for m in METRICS}, **tablet_row(folder), "steps": r["steps"],
                             "wall_clock_s": r["wall_clock_s"], "version": r["version"]})
    for q in su.quiets:
        add("relax", w / "relax" / f"q={q:g}", "relax_quiet", "relax_quiet",
            tab=w / "relax" / "tablets" / f"relax_quiet={q:g}", value=q)
    frame = pd.DataFrame(rows)
    if len(frame):
        frame = pd.concat([frame, records_rows(su, frame)], ignore_index=True)
        frame["label"] = [f"tc/{ts['tc'] / r['value']:.3g}" if r["part"] == "dt" else label(r["value"])
                          for _, r in frame.iterrows()]
    return frame


# What collect() gives per run; everything else the report derives from these.
RAW = ["part", "economy", "value", "case", *METRICS, "n", *TABLET_METRICS, "prep_wall_clock_s", "prep_steps", "steps",
       "wall_clock_s", "version", "label"]


def with_landed(frame, landed):
    """`frame` and the runs of the report `landed` (OUT/accuracy_cost.csv, committed) that it
    lacks: a work folder lost or started afresh (another machine, another session) loses no run
    that landed. A run is its (part, case, label); one in `frame` wins over its landed row."""
    import pandas as pd

    if not pathlib.Path(landed).exists():
        return frame
    old = pd.read_csv(landed, dtype={"value": str, "label": str})[RAW]
    old["value"] = [_number(v) for v in old["value"]]
    if not len(frame):
        return old
    key = lambda t: list(zip(t["part"], t["case"], t["label"].astype(str)))  # noqa: E731
    new = set(key(frame))
    both = pd.concat([frame, old[[k not in new for k in key(old)]]], ignore_index=True)
    order = {**{p: i for i, p in enumerate(PARTS)}, **{c: i for i, c in enumerate(CASES)}}
    return both.sort_values(["part", "case"], key=lambda c: c.map(order), kind="stable", ignore_index=True)


def _number(text):
    """A landed value as it was: an int, a float or a label (the table wrote each as str() does)."""
    for kind in (int, float):
        try:
            if str(kind(text)) == text:
                return kind(text)
        except ValueError:
            pass
    return text


def records_rows(su, frame):
    """The reference's series read every k-th record: the summary a coarser recording gives."""
    import pandas as pd

    rows = []
    ref = frame[frame["part"] == "ref"]
    if not len(ref) or not (su.work / "ref" / "sweep.csv").exists():
        return pd.DataFrame(rows)
    t = healdem.load_sweep(su.work / "ref")
    for _, r in t[t["status"] == "done"].iterrows():
        series, summary = healdem.load_results(su.work / "ref" / r["folder"] / "result")
        p = compression.CompressionParams(**summary["params"]["compression"])
        s, params = tablet.load_tablet(su.seed_tablets[1])
        refv = compression.setup(s, p, params)
        for k in (2, 5, 10):
            sub = series.iloc[::k].reset_index(drop=True)
            summ = compression.summarize(sub, p, refv)
            rows.append({"part": "records", "economy": "record_every [steps]", "value": k * p.record_every,
                         "case": _case_of(r), **{m: summ[m] for m in METRICS}, **tablet_row(su.seed_tablets[1]),
                         "steps": r["steps"], "wall_clock_s": r["wall_clock_s"], "version": r["version"]})
    return pd.DataFrame(rows)


def errors(frame, speeds=None):
    """Relative errors [-] of each metric (and of the tablet's) against the reference run of the
    same case, the largest of them (`error`), the cost and the speed-ups.

    The cost [s] is the compression's steps at the reference's measured ms/step, times, for
    another N, that N's ms/step over the reference tablet's from `speeds` (relative_speeds() of
    part n_speed, measured alone; without it another N's cost is unknown, NaN). A run's wall
    clock also counts what else the machine did meanwhile, its steps do not; `wall_clock_s` is
    kept as measured. `prep_speedup`: the reference tablet's preparation steps over the run's
    tablet's, at the reference's N. The healing events of another N are compared per particle."""
    import pandas as pd

    frame = frame.copy()
    ref = frame[frame["part"] == "ref"].set_index("case")
    ms_ref = frame["case"].map(ref["wall_clock_s"] / ref["steps"])
    size = pd.Series(1.0, index=frame.index)
    known = speeds or {}
    for i, r in frame[frame["n"] != frame["case"].map(ref["n"])].iterrows():
        size[i] = known.get(str(int(r["n"])), float("nan"))
    frame["cost_s"] = frame["steps"] * ms_ref * size
    # The reference's cost over the run's, as steps (the same ratio, exact: the reference's is 1,
    # where wall / (steps × wall / steps) need not round to 1).
    frame["speedup"] = frame["case"].map(ref["steps"]) / (frame["steps"] * size)
    frame["prep_speedup"] = (frame["case"].map(ref["prep_steps"]) / frame["prep_steps"]).where(
        frame["n"] == frame["case"].map(ref["n"]))
    per_particle = frame["case"].map(ref["n"]) / frame["n"]  # healing events grow with N: compared per particle
    for m in METRICS + TABLET_METRICS:
        base = frame["case"].map(ref[m])
        value = frame[m] * per_particle if m in EXTENSIVE else frame[m]
        frame[f"err_{m}"] = ((value - base) / base).abs()
    frame.loc[frame["case"] == "none", "err_healing_events"] = float("nan")  # no healing: 0 / 0
    frame.loc[frame["case"] == "none", "err_xi_max"] = float("nan")
    frame.loc[frame["n"] != frame["case"].map(ref["n"]), "err_L0"] = float("nan")  # another N: another size
    frame["error"] = frame[[f"err_{m}" for m in METRICS + TABLET_METRICS]].max(axis=1, skipna=True)
    return frame


def scatter(frame, part="seeds"):
    """The spread of each metric and case: the standard deviation over the seed-1 reference and
    the runs of `part`, relative to their mean. "seeds": the sample-to-sample scatter (three
    tablets); "noise": the noise floor (one tablet, Δt changed by 1e-6)."""
    out = {}
    for case in CASES:
        rows = frame[((frame["part"] == "ref") | (frame["part"] == part)) & (frame["case"] == case)]
        if len(rows) < 3:
            continue
        out[case] = {m: float(rows[m].std(ddof=1) / abs(rows[m].mean())) for m in METRICS + TABLET_METRICS
                     if rows[m].mean() != 0}
    return out


def pareto(points):
    """Indices of the points (wall clock, error) that no other beats on both."""
    front, best = [], math.inf
    for i, (t, e) in sorted(enumerate(points), key=lambda x: (x[1][0], x[1][1])):
        if e < best:
            front.append(i)
            best = e
    return front


def figure(frame, out, spread, noise):
    """Error against cost, log axes, per case: the error in σmax/σ0 (top, with the scatter over
    the tablets and the noise floor as lines) and the largest error of any metric (bottom), each
    with the economies' Pareto front."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(CASES), figsize=(11, 8), sharex=True, sharey="row")
    markers = dict(dt="o", tau_cos="s", seeds="*", noise="P", combos="v", n="^", relax="D", records="x")
    floor = 1e-5  # an error of 0 drawn at the floor
    for col, case in enumerate(CASES):
        rows = frame[(frame["case"] == case) & (frame["part"] != "ref")]
        ref = frame[(frame["part"] == "ref") & (frame["case"] == case)]
        for ax, column in zip(axes[:, col], ("err_sigma_max_over_sigma0", "error")):
            for part, g in rows.groupby("part"):
                ax.scatter(g["cost_s"], g[column].clip(lower=floor), marker=markers.get(part, "."), label=part)
                for _, r in g.iterrows():
                    ax.annotate(r["label"], (r["cost_s"], max(r[column], floor)), fontsize=6,
                                xytext=(3, 3), textcoords="offset points")
            for t in ref["wall_clock_s"]:
                ax.axvline(t, color="k", lw=0.8, ls=":", label="reference")
            if column != "error":
                for yard, style, name in ((spread, "--", "scatter (3 tablets)"), (noise, "-.", "noise floor")):
                    if case in yard:
                        ax.axhline(yard[case]["sigma_max_over_sigma0"], color="grey", lw=0.9, ls=style, label=name)
            econ = rows[~rows["part"].isin(NOT_ECONOMIES)]
            pts = list(zip(econ["cost_s"], econ[column].clip(lower=floor)))
            front = sorted((pts[i] for i in pareto(pts)))
            if front:
                ax.plot(*zip(*front), "k-", lw=0.8, alpha=0.6, label="Pareto front")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.grid(alpha=0.3, which="both")
        axes[0, col].set_title(f"{FIG8[case][2]}", fontsize=9)
        axes[1, col].set_xlabel("cost of the compression [s] (steps at the reference's ms/step)")
    axes[0, 0].set_ylabel("relative error of σmax/σ0")
    axes[1, 0].set_ylabel("largest relative error of any metric")
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)


def label(value):
    return value if isinstance(value, str) else f"{value:g}"


def yardstick(spread, floor):
    """Per case and metric, what one run cannot resolve: twice the larger of the scatter over the
    tablets and the noise floor (standard deviations of three runs each; twice: a 95 % band)."""
    return {case: {m: 2 * max(spread.get(case, {}).get(m, 0.0), floor.get(case, {}).get(m, 0.0))
                   for m in METRICS + TABLET_METRICS} for case in CASES if case in spread or case in floor}


def choices(frame, spread, floor):
    """For each case and error bound, the cheapest economy within it: on the error of σmax/σ0
    (`sigma_max`) and on the largest error of any metric (`all`); "yardstick": every metric
    within yardstick()'s band."""
    band = yardstick(spread, floor)
    out = {}
    for case in CASES:
        rows = frame[(frame["case"] == case) & ~frame["part"].isin(NOT_ECONOMIES)]
        out[case] = {}
        for metric, column in (("sigma_max", "err_sigma_max_over_sigma0"), ("all", "error")):
            for name, b in {"1%": 0.01, "5%": 0.05, "10%": 0.10, "yardstick": None}.items():
                if b is not None:
                    ok = rows[rows[column] < b]
                elif case not in band:
                    continue
                elif metric == "sigma_max":
                    ok = rows[rows[column] < band[case]["sigma_max_over_sigma0"]]
                else:
                    ok = rows[[all(not (r[f"err_{m}"] >= band[case][m]) for m in METRICS + TABLET_METRICS)
                               for _, r in rows.iterrows()]]
                if len(ok):
                    best = ok.sort_values("cost_s").iloc[0]
                    out[case][f"{metric} < {name}"] = {"part": best["part"], "value": best["value"],
                                                       "error": best[column], "speedup": best["speedup"]}
    return out


# The paper's studies (doc/protocol.md "The paper's studies"), per tablet: (figure, τcos [µs], runs).
# Fig. 5's rate axis 1/τcos = 1e-4 ... 1 at two points per decade; Fig. 7 at Fig. 4's moderately
# fast τcos = 8 with eight α; Figs. 9-11 seven 1/τD; Figs. 12-14 ten kSH/kc up to 1e6.
STUDIES = [("4", 8.0, 1), ("4", 320.0, 1), *(("5", t, 1) for t in (1e4, 3162.0, 1e3, 316.0, 100.0, 32.0, 10.0, 3.2, 1.0)),
           ("7", 8.0, 8), ("8", 320.0, 4), ("9-11", 320.0, 7), ("12-14", 320.0, 10)]
SEEDS = 3


def studies_cost(frame, dt_ratio):
    """Core-hours of the paper's studies on SEEDS tablets, with the reference's measured ms/step:
    a compression's steps are the reference's times τcos/320 (the same strain of the same
    tablet), divided by `dt_ratio` (the chosen Δt over the paper's)."""
    ref = frame[frame["part"] == "ref"]
    ms = float((ref["wall_clock_s"] / ref["steps"]).mean())
    steps = float(ref["steps"].mean())
    runs = sum(count * tau / 320.0 for _, tau, count in STUDIES)  # in reference compressions
    return SEEDS * runs * steps / dt_ratio * ms / 3600


def n_scaling(frame):
    """How a run's cost grows with N, per case: the exponents b of power laws fitted (least squares
    in log-log) to part n's runs, cost ∝ N^b, and of its two factors: the steps (each wall moves
    by strain × L0 / 2, L0 ∝ N^(1/3), along a cosine of fixed amplitude a_cos and period τcos) and
    the cost per step."""
    import numpy as np

    out = {}
    for case in CASES:
        rows = frame[(frame["part"] == "n") & (frame["case"] == case) & np.isfinite(frame["cost_s"])]
        if len(rows) < 2:
            continue
        logn = np.log(rows["n"].astype(float))
        fit = lambda y: float(np.polyfit(logn, np.log(y.astype(float)), 1)[0])  # noqa: E731
        out[case] = {"n": sorted(int(n) for n in rows["n"]), "cost": fit(rows["cost_s"]), "steps": fit(rows["steps"]),
                     "cost_per_step": fit(rows["cost_s"] / rows["steps"])}
    return out


def preset_dt_ratios(su):
    """Per preset, its Δt over the reference's (the seed 1 tablet's); only the paper's (1) with a
    package older than the presets (a study's pinned build)."""
    try:
        from healdem import presets
    except ImportError:
        return {"paper": 1.0}
    ts = time_scales(su.seed_tablets[1])
    out = {}
    for name in presets.PRESETS:
        p = compression.CompressionParams(**presets.preset(name))
        out[name] = compression.run_dt(p, ts["dt"], ts["tc"]) / ts["dt"]
    return out


def markdown(frame, band):
    """The table of doc/accuracy-cost.md: per run its speed-up and errors [%]; an error outside
    its metric's yardstick band is bold, and the last column says whether all are inside."""
    short = {"sigma_max_over_sigma0": "σmax/σ0", "strain_at_peak": "ε_peak", "elastic_slope": "C",
             "xi_max": "ξmax", "healing_events": "events", "volume_fraction": "ν", "coordination": "C_tab",
             "L0": "L0"}
    cols = [m for m in METRICS + TABLET_METRICS if frame[f"err_{m}"].fillna(0).gt(0).any()]
    lines = ["| part | value | case | steps | speed-up | " + " | ".join(f"{short[m]} [%]" for m in cols)
             + " | within the yardstick |",
             "|---|---|---|---|---|" + "---|" * len(cols) + "---|"]
    order = {**{p: i for i, p in enumerate(PARTS)}, **{c: i for i, c in enumerate(CASES)}}
    for _, r in frame.sort_values(["part", "case"], key=lambda c: c.map(order), kind="stable").iterrows():
        cells, inside = [], True
        for m in cols:
            e = r[f"err_{m}"]
            text = "" if e != e else f"{100 * e:.2g}"
            outside = e == e and e >= band.get(r["case"], {}).get(m, math.inf)
            cells.append(f"**{text}**" if outside else text)
            inside = inside and not outside
        within = ("yes" if inside else "no") if r["case"] in band else ""
        lines.append(f"| {r['part']} | {r['label']} | {r['case']} | {r['steps']:.3g} | {r['speedup']:.3g} | "
                     + " | ".join(cells) + f" | {within} |")
    return "\n".join(lines) + "\n"


def report(su, out):
    """Write the report in `out` from the runs in the work folder and those that landed there
    before (with_landed)."""
    out = pathlib.Path(out)
    frame = with_landed(collect(su), out / "accuracy_cost.csv")
    out.mkdir(parents=True, exist_ok=True)
    if not len(frame) or not (frame["part"] == "ref").any():
        print("no reference run done yet: nothing to report")
        return None
    speeds = speed_measurements(out / N_SPEED, su.work / "n" / N_SPEED)
    relative = relative_speeds(speeds)
    frame = errors(frame, relative)
    with atomic_path(out / "accuracy_cost.csv") as tmp:
        frame.to_csv(tmp, index=False)  # full precision: the landed rows are the study's record (with_landed)
    spread, floor = scatter(frame), scatter(frame, "noise")
    with atomic_path(out / "accuracy_cost.md") as tmp:
        tmp.write_text(markdown(frame, yardstick(spread, floor)))
    write_json(out / "summary.json", {"scatter": spread, "noise_floor": floor,
                                      "yardstick": yardstick(spread, floor), "choices": choices(frame, spread, floor),
                                      "n_scaling_exponents": n_scaling(frame),
                                      "studies_core_hours": {name: studies_cost(frame, ratio)
                                                             for name, ratio in preset_dt_ratios(su).items()},
                                      "machine": "2-core AMD EPYC VMs (each part's CPU: doc/accuracy-cost.md), "
                                                 "1 thread per run, 2 runs side by side",
                                      "healdem": sorted(set(frame["version"]))})
    figure(frame, out / "pareto.png", spread, floor)
    if speeds:
        write_json(out / N_SPEED, {"relative": relative, "measurements": speeds})
    for table in sorted(su.work.rglob("sweep.csv")):  # each part's own table, for the record
        name = "_".join(table.parent.relative_to(su.work).parts)
        landed_table(table, out / "sweeps" / f"{name}.csv")
    cols = ["part", "value", "case", "sigma_max_over_sigma0", "error", "wall_clock_s", "cost_s", "speedup"]
    print(frame[cols].to_string(index=False, float_format=lambda x: f"{x:.4g}"))
    return frame


def landed_table(table, landed):
    """Copy a part's sweep table onto its landed copy, keeping the landed rows of runs the new
    table lacks (by folder: the same run has the same folder)."""
    import pandas as pd

    new = pd.read_csv(table, dtype=str, keep_default_na=False)
    if landed.exists():
        old = pd.read_csv(landed, dtype=str, keep_default_na=False)
        new = pd.concat([old[~old["folder"].isin(new["folder"])], new], ignore_index=True)
    with atomic_path(landed) as tmp:
        new.to_csv(tmp, index=False)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    ap.add_argument("--work", default=str(pathlib.Path.home() / "healdem-studies" / "accuracy_cost"),
                    help="folder of the study's sweeps (large: results folders with series)")
    ap.add_argument("--out", default=str(ROOT / "doc" / "results" / "accuracy_cost"), help="the report's folder")
    ap.add_argument("--parts", default=",".join(p for p in PARTS if p != "records"),
                    help=f"comma-separated, of {PARTS} (records needs no runs: it is always reported)")
    ap.add_argument("--workers", type=int, default=2, help="runs side by side")
    ap.add_argument("--n", help="part n (and n_speed) for these N only, comma-separated (default: the study's)")
    ap.add_argument("--report-only", action="store_true", help="run nothing: report what is done")
    ap.add_argument("--smoke", action="store_true", help="every part at toy size (tests)")
    a = ap.parse_args(argv)
    parts = [p for p in a.parts.split(",") if p]
    bad = sorted(set(parts) - set(PARTS))
    if bad:
        ap.error(f"--parts {bad} unknown: valid parts are {PARTS}")
    try:
        n = [int(v) for v in a.n.split(",")] if a.n else None
    except ValueError:
        ap.error(f"--n {a.n!r}: give whole numbers of particles, comma-separated, such as 1728,4096")
    su = Setup(a.smoke, a.work, n)
    try:
        if not a.report_only:
            run_parts(su, parts, a.workers)
    except KeyboardInterrupt:
        print("interrupted: rerun the same command to resume", file=sys.stderr)
        return 130
    finally:
        report(su, a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
