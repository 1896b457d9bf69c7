"""The four-step tablet preparation of Herbst & Luding 2008, Sect. 3.1 (doc/design/PROTOCOL.md A).

    prepare("tablet/", n=1728, seed=1)       # or: /usr/bin/python3 -m healdem prepare --out tablet/

1. Loose initial sample: N spheres with Gaussian radii on a wide cubic lattice, Gaussian
   velocities; μ = 0, kc = 0; all six walls pushed with p1 (a smooth rise) until quiet.
2. Pressure sintering: x-, y-, z- fixed, x+, y+, z+ pushed with ps (a smooth rise from p1), μ = 1,
   kc = 0; walls y±, z± frictionless and non-adhesive, walls x± adhesive (kc_wall = 20 k2);
   held until quiet.
3. Pressure release: the particles' kc set to 0.2 k2, the pressure lowered co-sinusoidally from ps
   to p0 = 1e-5 ps over the half period t0 = 12.5.
4. Final relaxation: (a) until t = tr1 = 200 after the release began, the three fixed walls and
   three at p0; (b) tr2 = 50 with p0 on all six walls; (c) tr3 = 50 with the x walls fixed and the
   other four at p0.

Every number is a parameter (`TabletParams`, the paper's values as defaults). Each stage reports
ν, C, the box edges, the kinetic energy, its simulated time, steps, wall-clock and what ended it
(`stages.csv`). The state is saved after every stage (`<stage>.hdem`) and every `checkpoint_s`
seconds of wall-clock inside a stage (`checkpoint_<stage>.hdem`); calling `prepare` again on the
same folder resumes from the last save and ends with the tablet an uninterrupted run gives, bit
for bit. Choices the paper leaves open are parameters, documented in doc/protocol.md.
"""
from __future__ import annotations

import dataclasses
import json
import math
import pathlib
import time

import numpy as np

from . import _healdem as hd
from . import measure, parameters
from .io import atomic_path, exclusive, lock_beside, write_json
from .results import check_writable, is_results, read_json, version

CHECK_EVERY = 1000  # steps between the stage checks (quiet, progress, checkpoints)


def P(default, doc):
    """A parameter with its doc (shown by `python3 -m healdem ... --help`)."""
    return dataclasses.field(default=default, metadata={"doc": doc})


def T(cls, name, doc=None):
    """A parameter that is an engine's or material's (its field table, pkg/core/Fields.hpp, is
    the one registration): the table's default, and its doc and unit unless `doc` is given."""
    f = parameters.field(cls, name)
    return P(f["value"], doc or (f"{f['doc']} [{f['unit']}]" if f["unit"] else f["doc"]))


# HealMat's fields that the preparation sets itself, stage by stage; every other one is a
# TabletParams field of the same name (tests/python/test_parameters.py checks it).
SET_BY_STAGES = ("kc", "mu")


def need(params, ok, name, rule):
    """A parameter check: a ValueError naming the field, its value and what it must be."""
    if not ok:
        raise ValueError(f"{name} = {getattr(params, name)!r} is invalid: must be {rule}")


def _real(x) -> bool:
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, bool)


def _integer(x) -> bool:
    return isinstance(x, (int, np.integer)) and not isinstance(x, bool)


def need_types(params):
    """Every field of a parameter dataclass of its declared type (float: any real number, int: an
    integer, str: a string), before its value is checked: `k_sh="5"` names k_sh."""
    kinds = {"float": (_real, "a number"), "int": (_integer, "an integer"),
             "str": (lambda x: isinstance(x, str), "a string"), "bool": (lambda x: isinstance(x, bool), "True or False")}
    for f in dataclasses.fields(params):
        ok, rule = kinds[f.type if isinstance(f.type, str) else f.type.__name__]
        need(params, ok(getattr(params, f.name)), f.name, rule)


def run_options(threads, checkpoint_s):
    """The checks of the options that do not change a result: threads [-], checkpoint_s [s]."""
    if not _integer(threads) or threads < 1:
        raise ValueError(f"threads = {threads!r} is invalid: must be an integer >= 1")
    if not _real(checkpoint_s) or not checkpoint_s >= 0 or math.isinf(checkpoint_s):
        raise ValueError(f"checkpoint_s = {checkpoint_s!r} is invalid: must be >= 0 s of wall clock "
                         "(0: a checkpoint at every check)")


@dataclasses.dataclass(frozen=True)
class TabletParams:
    """Every parameter of the preparation (units mm, mg, µs; pressure 1e9 Pa)."""

    n: int = P(1728, "particles (on the first sites of a ceil(n^(1/3))^3 lattice)")
    seed: int = P(1, "seed of the radii and the initial velocities")
    radius_mean: float = P(0.005, "mean radius a0 [mm]")
    radius_std: float = P(0.00072, "standard deviation of the radii w_a [mm]")
    radius_min: float = P(0.003, "lower cut-off of the radii [mm]")
    radius_max: float = P(0.0075, "upper cut-off of the radii [mm]")
    lattice_gap: float = P(0.1, "lattice pitch = 2 radius_max (1 + gap): nothing touches")
    velocity_std: float = P(0.005, "initial velocity, per component [mm/µs]")
    density: float = T("HealMat", "density", "particle density ρ [mg/mm³] (Table 1, as the next six)")
    k1: float = T("HealMat", "k1", "virgin loading stiffness [mg/µs²]")
    k2: float = T("HealMat", "k2", "un/reloading stiffness [mg/µs²]")
    kt: float = T("HealMat", "kt", "tangential stiffness [mg/µs²]")
    gamma_n: float = T("HealMat", "gamma_n", "normal viscosity [mg/µs]")
    gamma_t: float = T("HealMat", "gamma_t", "tangential viscosity [mg/µs]")
    phi_f: float = T("HealMat", "phi_f", "plastic overlap φf [-]")
    gamma_b: float = T("BackgroundDamping", "gamma_b", "background damping γb [mg/µs]")
    gamma_br: float = T("BackgroundDamping", "gamma_br", "rotational background damping γbr [mg/µs]")
    mu: float = P(1.0, "particle friction from step 2 on (0 in step 1)")
    kc_ratio: float = P(0.2, "kc/k2 of the particles from step 3 on (0 before)")
    kc_wall_ratio: float = P(20.0, "kc_wall/k2 of the x walls from step 2 on")
    mu_wall_x: float = P(0.0, "friction of the x walls (the paper calls them adhesive only); the others have none")
    p1: float = P(0.5, "step 1 pressure [1e9 Pa]")
    ps: float = P(10.0, "sintering pressure [1e9 Pa]")
    p0_ratio: float = P(1e-5, "residual pressure p0 = p0_ratio ps [-]")
    t_rise1: float = P(0.5, "smooth (cosine) rise of p1 [µs]")
    t_rise2: float = P(1.0, "smooth rise from p1 to ps [µs]")
    quiet: float = P(1e-22, "kinetic energy per particle that ends steps 1 and 2 [mg mm²/µs²]")
    t_max1: float = P(20.0, "the longest step 1 may last [µs]")
    t_max2: float = P(20.0, "the longest step 2 may last [µs]")
    t0: float = P(12.5, "half period of the pressure release [µs]")
    tr1: float = P(200.0, "step 4a lasts until tr1 after the release began [µs]")
    tr2: float = P(50.0, "step 4b [µs]")
    tr3: float = P(50.0, "step 4c [µs]")
    relax_quiet: float = P(0.0, "kinetic energy per particle that ends each relaxation step (4a, 4b, 4c) before its "
                                "length [mg mm²/µs²]; 0: the paper's fixed lengths")
    dt: float = P(5e-6, "time step [µs]")
    records: int = P(2000, "rows of each stage's time series (at most about)")
    energy: bool = P(False, "the energy balance's columns in each stage's series, each stage's from its own first "
                            "step (an EnergyTracker; doc/energy.md)")

    def __post_init__(self):
        need_types(self)
        for f in dataclasses.fields(self):  # first: a NaN or an infinity is named as itself, never a neighbour
            if f.type in ("float", float):
                need(self, math.isfinite(getattr(self, f.name)), f.name, "a finite number")
        need(self, _integer(self.n) and self.n >= 2, "n", "an integer >= 2")
        need(self, _integer(self.seed) and self.seed >= 0, "seed", "an integer >= 0")
        need(self, self.radius_min > 0, "radius_min", "> 0 mm")
        need(self, self.radius_min < self.radius_mean, "radius_min", f"< radius_mean = {self.radius_mean} mm")
        need(self, self.radius_max > self.radius_mean, "radius_max", f"> radius_mean = {self.radius_mean} mm")
        need(self, self.radius_std >= 0, "radius_std", ">= 0 mm")
        # The radii are drawn from N(radius_mean, radius_std) until inside the cut-offs: a spread
        # that keeps under 1 draw in 1000 would draw (nearly) forever.
        keep = 1.0 if self.radius_std == 0 else 0.5 * (
            math.erf((self.radius_max - self.radius_mean) / (math.sqrt(2) * self.radius_std)) -
            math.erf((self.radius_min - self.radius_mean) / (math.sqrt(2) * self.radius_std)))
        need(self, keep >= 1e-3, "radius_std", f"small enough that N(radius_mean, radius_std) falls between the "
             f"cut-offs radius_min and radius_max at least once in 1000 draws (it does {keep:.3g} of the time)")
        need(self, self.lattice_gap > 0, "lattice_gap", "> 0 (the lattice must leave every particle free)")
        for name in ("velocity_std", "kt", "gamma_n", "gamma_t", "gamma_b", "gamma_br", "mu", "kc_ratio",
                     "kc_wall_ratio", "mu_wall_x", "t_rise1", "t_rise2", "relax_quiet"):
            need(self, math.isfinite(getattr(self, name)) and getattr(self, name) >= 0, name, ">= 0")
        for name in ("density", "k2", "p1", "ps", "quiet", "t_max1", "t_max2", "t0", "dt", "records"):
            need(self, math.isfinite(getattr(self, name)) and getattr(self, name) > 0, name, "> 0")
        need(self, 0 < self.k1 < self.k2, "k1", f"0 < k1 < k2 = {self.k2}")
        need(self, 0 < self.p0_ratio < 1, "p0_ratio", "0 < p0_ratio < 1")
        need(self, self.tr1 >= self.t0, "tr1", f">= t0 = {self.t0} µs (it counts from the start of the release)")
        need(self, self.tr2 >= 0, "tr2", ">= 0 µs")
        need(self, self.tr3 >= 0, "tr3", ">= 0 µs")

    @property
    def p0(self) -> float:
        return self.p0_ratio * self.ps

    def material(self, mu: float) -> hd.HealMat:
        """The particles' HealMat: every field from these parameters, kc = 0 (step 3 sets it)."""
        own = {n: getattr(self, n) for n in parameters.names("HealMat") if n not in SET_BY_STAGES}
        return hd.HealMat(**own, kc=0.0, mu=mu)


# Fields added after the first release, with the value that keeps a preparation as it was before:
# left out of the names made from the parameters at that value (a sweep's folders), so that what
# an earlier healdem named keeps its name.
ADDED = {"relax_quiet": 0.0, "energy": False}


def param_differences(theirs: dict, mine: dict, added: dict = ADDED) -> dict:
    """The parameters in which two runs differ, {name: (theirs, these)}; a field of `added` that
    `theirs` lacks (written before it existed) counts at its earlier behaviour's value."""
    a, b = {**added, **theirs}, {**added, **mine}
    return {k: (a.get(k), b.get(k)) for k in dict.fromkeys([*b, *a]) if a.get(k) != b.get(k)}


def start_warnings(s) -> list[str]:
    """The warnings of a scene's last run start (a coarse dt, a coarsely resolved adhesive branch)."""
    return [m for m in s.messages if m.startswith("WARNING")]


def identity_params(params: dict, added: dict = ADDED) -> dict:
    """`params` without the fields of `added` (the tablet's ADDED, or the compression's) at their
    earlier behaviour's value."""
    return {k: v for k, v in params.items() if not (k in added and v == added[k])}


@dataclasses.dataclass(frozen=True)
class Stage:
    name: str
    what: str
    setup: callable             # changes the scene when the stage begins
    duration: callable = None   # params -> fixed length [µs]; None: until quiet, at most t_max
    rise: callable = None       # params -> the pressure rise before which it cannot be quiet [µs]
    t_max: callable = None
    relaxes: bool = False       # a fixed length that p.relax_quiet > 0 may end when quiet


# ---- the four steps, as the paper's Sect. 3.1 ---------------------------------------------------

def initial_scene(p: TabletParams) -> hd.Scene:
    """3.1.1: N spheres, Gaussian radii cut to [radius_min, radius_max], on a wide cubic lattice in a
    box of six walls, touching neither each other nor a wall; Gaussian velocities."""
    rng = np.random.default_rng(p.seed)
    radii = rng.normal(p.radius_mean, p.radius_std, p.n)
    while (out := (radii < p.radius_min) | (radii > p.radius_max)).any():
        radii[out] = rng.normal(p.radius_mean, p.radius_std, out.sum())
    side = math.ceil(round(p.n ** (1 / 3), 9))
    pitch = 2 * p.radius_max * (1 + p.lattice_gap)
    grid = (np.arange(side) + 0.5) * pitch
    pos = np.array(np.meshgrid(grid, grid, grid, indexing="ij")).reshape(3, -1).T[:p.n]
    s = hd.Scene()
    s.add_material(p.material(mu=0.0))    # 0: step 1, frictionless
    s.add_material(p.material(mu=p.mu))   # 1: from step 2 on
    s.add_spheres(pos, radii, material=0, velocities=rng.normal(0, p.velocity_std, (p.n, 3)))
    s.set_box([0, 0, 0], [side * pitch] * 3)
    s.engines = [hd.ForceResetter(), hd.Collider(), hd.InteractionLoop(),
                 hd.BackgroundDamping(**{n: getattr(p, n) for n in parameters.names("BackgroundDamping")}), hd.WallController(),
                 hd.NewtonIntegrator()] + ([hd.EnergyTracker()] if p.energy else []) + [hd.Recorder(energy=p.energy)]
    s.dt = p.dt
    return s


def loose(s, p):
    for w in s.walls:
        w.mu, w.kc = 0.0, 0.0
        w.set_pressure(hd.Schedule.cosine_ramp(0.0, p.p1, s.time, p.t_rise1))


def sinter(s, p):
    s.material[:] = 1  # μ on
    for w in s.walls:
        if w.side < 0:
            w.fix()
        else:
            w.set_pressure(hd.Schedule.cosine_ramp(p.p1, p.ps, s.time, p.t_rise2))
        w.mu, w.kc = (p.mu_wall_x, p.kc_wall_ratio * p.k2) if w.axis == 0 else (0.0, 0.0)


def release(s, p):
    s.kc[:] = p.kc_ratio * p.k2
    for w in s.walls:
        if w.side > 0:
            w.set_pressure(hd.Schedule.cosine_ramp(p.ps, p.p0, s.time, p.t0))


def relax(s, p):
    pass  # the three fixed walls stay, the other three hold p0 (the release's end value)


def symmetrize(s, p):
    for w in s.walls:
        w.set_pressure(hd.Schedule.constant(p.p0))


def fix_x(s, p):
    s.wall("x-").fix()
    s.wall("x+").fix()


STAGES = (
    Stage("1_loose", "all six walls at p1, mu = 0, kc = 0, until quiet", loose,
          rise=lambda p: p.t_rise1, t_max=lambda p: p.t_max1),
    Stage("2_sintering", "x-, y-, z- fixed, x+, y+, z+ at ps, mu = 1, x walls adhesive, until quiet", sinter,
          rise=lambda p: p.t_rise2, t_max=lambda p: p.t_max2),
    Stage("3_release", "kc = 0.2 k2; the pressure lowered co-sinusoidally from ps to p0 over t0", release,
          duration=lambda p: p.t0),
    Stage("4a_relaxation", "three walls fixed, three at p0, until tr1 after the release began", relax,
          duration=lambda p: p.tr1 - p.t0, relaxes=True),
    Stage("4b_symmetric", "p0 on all six walls for tr2", symmetrize, duration=lambda p: p.tr2, relaxes=True),
    Stage("4c_x_fixed", "x walls fixed, the other four at p0, for tr3", fix_x, duration=lambda p: p.tr3,
          relaxes=True),
)

STAGE_COLUMNS = ("stage", "ended_by", "volume_fraction", "coordination", "coordination_no_rattlers",
                 "coordination_walls", "lx", "ly", "lz", "kinetic_energy", "time", "steps", "stage_time", "stage_steps", "wall_clock_s",
                 "ms_per_step")


# ---- running, saving, resuming --------------------------------------------------------------------

def _is_tablet_folder(d: pathlib.Path) -> bool:
    """A folder `prepare` wrote (its params.json holds preparation parameters)."""
    try:
        return "params" in json.loads((d / "params.json").read_text()) and not (d / "summary.json").exists()
    except (OSError, ValueError):
        return False


class _Folder:
    """The preparation's folder: params.json, progress.json (what is done, the stage under way),
    the stage states, the checkpoints, stages.csv, the time series and log.txt."""

    def __init__(self, out, params):
        self.dir = pathlib.Path(out)
        check_writable(self.dir, ours=_is_tablet_folder, what="tablet folder")
        mine = dataclasses.asdict(params)
        path = self.dir / "params.json"
        if path.exists():
            # A field added since the folder's healdem wrote it (ADDED) has there the value that
            # kept the preparation as it was; any other missing field is a difference.
            diff = param_differences(read_json(path)["params"], mine)
            if diff:
                progress = read_json(self.dir / "progress.json") if (self.dir / "progress.json").exists() else {}
                if not progress.get("failed"):
                    raise ValueError(f"{self.dir} holds a preparation with other parameters (theirs, these): "
                                     f"{diff}; give another --out or the same parameters to resume it")
                # A preparation that stopped with an error (its dt above the network's bound, an
                # unstable stage) would stop there again: its corrected rerun starts afresh in its
                # folder, which loses only what it wrote (its stages, checkpoints and series; the log stays).
                names = [st.name for st in STAGES]
                for f in [*(self.state(n) for n in names), *(self.checkpoint(n) for n in names),
                          *(self.dir / f"series_{n}.csv{z}" for n in names for z in ("", ".gz")),
                          self.dir / "stages.csv", self.dir / "progress.json", path]:
                    f.unlink(missing_ok=True)
                self.log(f"started afresh with other parameters (theirs, these): {diff}; the last attempt had "
                         f"stopped in {progress['failed']}")
        self.dir.mkdir(parents=True, exist_ok=True)
        if not path.exists():
            write_json(path, {"params": mine, "version": version()})
        self.progress_path = self.dir / "progress.json"
        self.progress = (read_json(self.progress_path) if self.progress_path.exists()
                         else {"done": [], "current": None})

    def state(self, name):
        return self.dir / f"{name}.hdem"

    def checkpoint(self, name):
        return self.dir / f"checkpoint_{name}.hdem"

    def save_progress(self):
        write_json(self.progress_path, self.progress)

    def log(self, line, echo=False):
        """One line of log.txt (every session of a preparation), printed if `echo`. The log is
        rewritten whole into a temporary, then renamed: a kill leaves the old log or the new one,
        never half a line."""
        stamp = time.strftime("%Y-%m-%d %H:%M:%S")
        path = self.dir / "log.txt"
        old = path.read_text() if path.exists() else ""
        with atomic_path(path) as tmp:
            tmp.write_text(f"{old}{stamp} {line}\n")
        if echo:
            print(line, flush=True)

    def write_stages(self):
        import pandas as pd

        with atomic_path(self.dir / "stages.csv") as tmp:
            pd.DataFrame(self.progress["done"], columns=STAGE_COLUMNS).to_csv(tmp, index=False)


def _log_warnings(folder, s, stage, progress):
    """The warnings of a stage's run start in log.txt."""
    for m in start_warnings(s):
        folder.log(f"{stage.name}: {m}", echo=progress)


def _recorder(s):
    return next(e for e in s.engines if isinstance(e, hd.Recorder))


def _run_stage(s, stage, p, folder, current, progress, checkpoint_s):
    """Run `stage` from the scene's step on; returns how it ended."""
    start_step, start_time = current["start_step"], current["start_time"]
    duration = stage.duration(p) if stage.duration else None
    span = duration if duration is not None else stage.t_max(p)
    total = round(span / p.dt)
    _recorder(s).interval = max(100, total // p.records)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=round(span, 6), unit="µs", desc=stage.name, leave=True, mininterval=2.0,
                   bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.3g}/{total:.4g} µs [{elapsed}<{remaining}{postfix}]")
    clock = {"saved": time.monotonic(), "run": time.monotonic(), "steps": s.step}
    ended = ["duration" if duration is not None else "t_max"]

    def check():
        now = time.monotonic()
        ekin = measure.kinetic_energy(s) / s.n
        if bar is not None:
            rate = (s.step - clock["steps"]) / max(now - clock["run"], 1e-9)
            bar.set_postfix_str(f"Ekin/N={ekin:.3g}, {rate:.0f} steps/s", refresh=False)
            bar.update(round(s.time - start_time, 6) - bar.n)  # redraws at most every mininterval
        if now - clock["saved"] >= checkpoint_s:
            current["wall_clock_s"] += now - clock["saved"]
            clock["saved"] = now
            s.save(str(folder.checkpoint(stage.name)))
            folder.save_progress()
        if duration is None and s.time - start_time >= stage.rise(p) and ekin < p.quiet:
            ended[0] = "quiet"
            return True
        if stage.relaxes and ekin < p.relax_quiet:
            ended[0] = "quiet"
            return True
        return False

    try:
        s.run(max(total - (s.step - start_step), 0), until=check, check_every=CHECK_EVERY, progress=False)
    finally:
        if bar is not None:
            bar.close()
    current["wall_clock_s"] += time.monotonic() - clock["saved"]
    return ended[0]


def prepare(out, n: int = 1728, seed: int = 1, threads: int = 1, progress: bool = True, checkpoint_s: float = 300,
            **params):
    """Prepare (or resume preparing) a tablet in the folder `out`; returns stages.csv as a DataFrame.

    n, seed and every field of TabletParams (by keyword) set the preparation; threads [-] and
    checkpoint_s [s of wall-clock between checkpoints] do not change the result. Everything is
    checked before the first byte is written: a refused call leaves nothing behind. One process
    at a time prepares a folder: a second one meanwhile is refused at once, naming the other's pid."""
    p = TabletParams(n=n, seed=seed, **params)
    run_options(threads, checkpoint_s)
    _probe(p)
    out = pathlib.Path(out)
    if not _is_tablet_folder(out):
        check_writable(out, ours=_is_tablet_folder, what="tablet folder")
    out.parent.mkdir(parents=True, exist_ok=True)
    with exclusive(lock_beside(out), f"tablet folder {out}"):  # one process at a time prepares a folder
        return _prepare(out, p, threads, progress, checkpoint_s)


def _prepare(out, p, threads, progress, checkpoint_s):
    """prepare's body, run while it holds the folder's lock."""
    import pandas as pd

    folder = _Folder(out, p)
    done = folder.progress["done"]
    if len(done) == len(STAGES):
        if not folder.state("tablet").exists():  # a kill between the last stage and the tablet's save
            last = folder.state(STAGES[-1].name)
            if not last.exists():
                raise ValueError(f"{folder.dir}: the preparation is done but tablet.hdem and {last.name} are both "
                                 "missing: nothing to make the tablet from; prepare it again in a new folder")
            hd.Scene.load(str(last)).save(str(folder.state("tablet")))
            folder.log(f"tablet.hdem made again from {last.name}")
        return pd.DataFrame(done, columns=STAGE_COLUMNS)
    s = None
    for k, stage in enumerate(STAGES):
        if k < len(done):
            continue
        current = folder.progress["current"]
        if current is not None and current["stage"] == stage.name and folder.checkpoint(stage.name).exists():
            s = hd.Scene.load(str(folder.checkpoint(stage.name)))  # resume inside the stage
            folder.log(f"{stage.name}: resumed at t = {s.time:.6g} µs (step {s.step}) from its checkpoint",
                       echo=progress)
        else:
            if s is None:
                s = hd.Scene.load(str(folder.state(STAGES[k - 1].name))) if k else initial_scene(p)
            stage.setup(s, p)
            for e in s.engines:  # each stage's balance from its start: the setup changed kc, μ, the walls
                if isinstance(e, hd.EnergyTracker):
                    e.reset()
            current = {"stage": stage.name, "start_step": s.step, "start_time": s.time, "wall_clock_s": 0.0}
            folder.progress["current"] = current
            folder.save_progress()
            folder.log(f"{stage.name}: started at t = {s.time:.6g} µs ({stage.what}); healdem {version()}")
        s.log = None
        s.threads = threads
        try:
            ended = _run_stage(s, stage, p, folder, current, progress, checkpoint_s)
        except (ValueError, RuntimeError) as e:  # refused on the way (a dt above the network's bound) or unstable
            _log_warnings(folder, s, stage, progress)
            # The protocol runs no stage above the stability bound: the engine's advice to force it is not for it.
            message = " ".join(str(e).split()).replace(", or set force_dt = True to run anyway", "")
            folder.progress["failed"] = f"{stage.name}: {message}"
            folder.save_progress()
            folder.log(f"{stage.name}: stopped: {message}")
            raise type(e)(message) from None
        _log_warnings(folder, s, stage, progress)
        rec = _recorder(s)
        with atomic_path(folder.dir / f"series_{stage.name}.csv") as tmp:
            rec.frame().to_csv(tmp, index=False, float_format="%.9g")
        rec.clear()
        s.save(str(folder.state(stage.name)))
        m = measure.sample(s)
        steps = s.step - current["start_step"]
        row = {"stage": stage.name, "ended_by": ended, **{c: m[c] for c in STAGE_COLUMNS if c in m},
               "stage_time": s.time - current["start_time"], "stage_steps": steps,
               "wall_clock_s": current["wall_clock_s"],
               "ms_per_step": 1e3 * current["wall_clock_s"] / steps if steps else float("nan")}
        done.append(row)
        folder.progress["current"] = None
        folder.progress.pop("failed", None)  # an attempt that got past its stop (a transient fault)
        folder.save_progress()
        folder.write_stages()
        folder.checkpoint(stage.name).unlink(missing_ok=True)
        folder.log(f"{stage.name}: ended by {ended} at t = {s.time:.4g} µs: nu = {m['volume_fraction']:.4f}, "
                   f"C = {m['coordination']:.3f}, box {m['lx']:.4f} x {m['ly']:.4f} x {m['lz']:.4f} mm, "
                   f"{steps} steps in {current['wall_clock_s']:.0f} s", echo=progress)
    s.save(str(folder.state("tablet")))
    try:  # a figure can never cost the tablet
        stages_figure(folder.dir, folder.dir / "stages.png")
    except Exception as e:  # noqa: BLE001
        folder.log(f"warning: stages.png not drawn: {type(e).__name__}: {e}", echo=True)
    return pd.DataFrame(done, columns=STAGE_COLUMNS)


# Fields that change only the stages after the one named: a preparation that differs from another
# in them alone shares that one's stages up to there (`branch`).
CHANGES_AFTER = {"relax_quiet": "3_release"}


def branch(source, out, **changes):
    """Start the preparation in `out` that differs from the one in `source` only in `changes`
    (fields of CHANGES_AFTER) from the stages those fields do not change: the stages up to there
    are copied from `source` (their states, series and rows: exactly what preparing from scratch
    would make), and `prepare(out, **its parameters)` then runs the rest. `source` must have
    finished those stages and kept the last one's state (<stage>.hdem). Returns the parameters
    to give `prepare` (a dict)."""
    source, out = pathlib.Path(source), pathlib.Path(out)
    bad = sorted(set(changes) - set(CHANGES_AFTER))
    if bad:
        raise ValueError(f"branch: {bad} change(s) stages from the first on: only {sorted(CHANGES_AFTER)} can branch "
                         "a preparation; prepare it from scratch")
    if not changes:
        raise ValueError("branch: no parameter changed; use the source tablet itself")
    names = [st.name for st in STAGES]
    upto = min(names.index(CHANGES_AFTER[k]) for k in changes)
    if not _is_tablet_folder(source):
        raise ValueError(f"{source} is not a tablet folder (no params.json and progress.json written by prepare)")
    params = {**ADDED, **read_json(source / "params.json")["params"], **changes}
    p = TabletParams(**params)  # checked now
    done = read_json(source / "progress.json")["done"][:upto + 1]
    if len(done) <= upto or not (source / f"{names[upto]}.hdem").exists():
        raise ValueError(f"{source} has not finished {names[upto]} or no longer keeps {names[upto]}.hdem: nothing to branch "
                         "from; prepare from scratch")
    out.parent.mkdir(parents=True, exist_ok=True)
    with exclusive(lock_beside(out), f"tablet folder {out}"):
        return _branch(source, out, p, done, upto, changes, params)


def _branch(source, out, p, done, upto, changes, params):
    """branch's copy, made while it holds the folder's lock."""
    import shutil

    names = [st.name for st in STAGES]
    last = source / f"{names[upto]}.hdem"
    folder = _Folder(out, p)
    if folder.progress["done"]:
        return params  # branched before (prepare resumes it)
    for st in names[:upto + 1]:
        for name in (f"series_{st}.csv", f"series_{st}.csv.gz"):
            if (source / name).exists():
                with atomic_path(out / name) as tmp:
                    shutil.copyfile(source / name, tmp)
    with atomic_path(out / last.name) as tmp:
        shutil.copyfile(last, tmp)
    folder.progress = {"done": done, "current": None}
    folder.save_progress()  # last: the folder is a preparation with these stages done from here on
    folder.write_stages()
    folder.log(f"branched from {source.resolve()} after {names[upto]} ({changes})")
    return params


def _probe(p: TabletParams):
    """Every stage's setup applied to a scratch scene and started (no step): the materials, the
    walls' settings and dt against each stage's stiffest branch, refused before anything is
    written."""
    s = initial_scene(p)
    s.log = None
    for stage in STAGES:
        stage.setup(s, p)
        s.start()


def read_series(folder, stage):
    """A stage's time series (series_<stage>.csv or .csv.gz), a pandas DataFrame."""
    import pandas as pd

    folder = pathlib.Path(folder)
    for name in (f"series_{stage}.csv", f"series_{stage}.csv.gz"):
        if (folder / name).exists():
            return pd.read_csv(folder / name)
    raise ValueError(f"{folder} has no series for stage {stage}")


def stages_figure(folder, out, stages=None):
    """The paper's Figs. 2 and 3 kind: kinetic energy and coordination number against the time
    since the start of the first stage drawn (log axes), one line per stage (default: all that
    have a series). Writes the PNG `out` atomically; returns the matplotlib Figure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd

    folder = pathlib.Path(folder)
    names = stages or [st.name for st in STAGES if any(folder.glob(f"series_{st.name}.csv*"))]
    data = pd.concat([read_series(folder, name).assign(stage=name) for name in names])
    t0 = data["t"].iloc[0]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(9, 3.4))
    for stage, d in data.groupby("stage", sort=False):
        t = d["t"] - t0
        ax1.loglog(t, d["ekin_trans"] + d["ekin_rot"], lw=1, label=stage)
        ax2.semilogx(t, d["coordination"], lw=1, label=stage)
    for ax in (ax1, ax2):
        ax.set_xlabel("t since the start of the first stage drawn [µs]")
        ax.grid(alpha=0.3, which="both")
    ax1.set_ylabel("kinetic energy [mg mm²/µs²]")
    ax2.set_ylabel("coordination (particle contacts)")
    ax2.legend(fontsize=7)
    fig.suptitle(f"tablet preparation: {folder.resolve().name}", fontsize=9)
    fig.tight_layout()
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)
    return fig


def tablet_identity(folder) -> dict:
    """What names a tablet in the results made from it: its folder (absolute) and a SHA-256 of its
    content, tablet.hdem's bytes followed by its preparation parameters (params.json's, as
    canonical JSON)."""
    import hashlib

    d = pathlib.Path(folder).resolve()
    h = hashlib.sha256()
    with open(d / "tablet.hdem", "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    h.update(json.dumps(read_json(d / "params.json").get("params"), sort_keys=True).encode())
    return {"folder": str(d), "sha256": h.hexdigest()}


def load_tablet(folder) -> tuple[hd.Scene, dict]:
    """The prepared tablet of a folder written by `prepare` and its parameters (params.json).
    A missing, unfinished or foreign folder is a ValueError saying which."""
    d = pathlib.Path(folder)
    if d.is_file():
        raise ValueError(f"tablet {d} is a file: give the tablet's folder, the one prepare wrote"
                         + (f" ({d.parent})" if d.name == "tablet.hdem" else ""))
    if not d.is_dir():
        raise ValueError(f"tablet folder {d} does not exist (prepare one: python3 -m healdem prepare --out {d})")
    if not (d / "params.json").exists():
        raise ValueError(f"{d} is not a tablet folder: it has no params.json (written by healdem prepare)")
    if is_results(d) or (d / "series.csv").exists() or "compression" in read_json(d / "params.json"):
        raise ValueError(f"{d} is a compression's results folder, not a tablet folder: give the tablet it was "
                         "compressed from (its params.json names it)")
    if not (d / "tablet.hdem").exists():
        raise ValueError(f"{d}: the preparation is not finished (no tablet.hdem); run prepare on it again to resume")
    params = read_json(d / "params.json").get("params")
    if not isinstance(params, dict):
        raise ValueError(f"{d / 'params.json'} holds no preparation parameters: {d} is not a tablet folder")
    s = hd.Scene.load(str(d / "tablet.hdem"))
    if len(s.walls) != 6:
        raise ValueError(f"{d / 'tablet.hdem'} is not a tablet: it has {len(s.walls)} walls, a tablet has six")
    if s.n != params.get("n"):
        raise ValueError(f"{d / 'tablet.hdem'} holds {s.n} particles but {d / 'params.json'} says n = "
                         f"{params.get('n')}: the folder mixes two preparations")
    if measure.touching_pairs(s).size == 0:
        raise ValueError(f"{d / 'tablet.hdem'} is not a tablet: no particle touches another (C = 0), so it "
                         "has no strength to measure")
    missing = [k for k in ("n", "k2", "radius_mean", "ps", "p0_ratio") if k not in params]  # what compressions read
    if missing:
        raise ValueError(f"{d / 'params.json'} lacks the preparation parameters {', '.join(missing)}: a tablet of "
                         "another healdem, or an edited file; prepare the tablet again")
    return s, params
