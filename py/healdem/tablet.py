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
for bit. Choices the paper leaves open are parameters, documented in doc/tablet.md.
"""
from __future__ import annotations

import dataclasses
import json
import math
import pathlib
import time

import numpy as np

from . import _healdem as hd
from . import measure
from .io import atomic_path

CHECK_EVERY = 1000  # steps between the stage checks (quiet, progress, checkpoints)


def P(default, doc):
    """A parameter with its doc (shown by `python3 -m healdem ... --help`)."""
    return dataclasses.field(default=default, metadata={"doc": doc})


def need(params, ok, name, rule):
    """A parameter check: a ValueError naming the field, its value and what it must be."""
    if not ok:
        raise ValueError(f"{name} = {getattr(params, name)!r} is invalid: must be {rule}")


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
    density: float = P(2.0, "particle density ρ [mg/mm³] (Table 1, as the next six)")
    k1: float = P(2.5, "virgin loading stiffness [mg/µs²]")
    k2: float = P(5.0, "un/reloading stiffness [mg/µs²]")
    kt: float = P(1.0, "tangential stiffness [mg/µs²]")
    gamma_n: float = P(5e-5, "normal viscosity [mg/µs]")
    gamma_t: float = P(1e-5, "tangential viscosity [mg/µs]")
    phi_f: float = P(0.05, "plastic overlap φf [-]")
    gamma_b: float = P(2e-4, "background damping γb [mg/µs]")
    gamma_br: float = P(5e-5, "rotational background damping γbr [mg/µs]")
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
    dt: float = P(5e-6, "time step [µs]")
    records: int = P(2000, "rows of each stage's time series (at most about)")

    def __post_init__(self):
        need(self, isinstance(self.n, int) and self.n >= 2, "n", "an integer >= 2")
        need(self, isinstance(self.seed, int), "seed", "an integer")
        need(self, 0 < self.radius_min < self.radius_mean < self.radius_max, "radius_mean",
             f"between radius_min = {self.radius_min} and radius_max = {self.radius_max} mm")
        need(self, self.radius_std >= 0, "radius_std", ">= 0 mm")
        need(self, self.lattice_gap > 0, "lattice_gap", "> 0 (the lattice must leave every particle free)")
        for name in ("velocity_std", "kt", "gamma_n", "gamma_t", "gamma_b", "gamma_br", "mu", "kc_ratio",
                     "kc_wall_ratio", "mu_wall_x", "t_rise1", "t_rise2"):
            need(self, math.isfinite(getattr(self, name)) and getattr(self, name) >= 0, name, ">= 0")
        for name in ("density", "k2", "p1", "ps", "quiet", "t_max1", "t_max2", "t0", "dt", "records"):
            need(self, math.isfinite(getattr(self, name)) and getattr(self, name) > 0, name, "> 0")
        need(self, 0 < self.k1 < self.k2, "k1", f"0 < k1 < k2 = {self.k2}")
        need(self, 0 < self.p0_ratio < 1, "p0_ratio", "0 < p0_ratio < 1")
        need(self, self.tr1 >= self.t0, "tr1", f">= t0 = {self.t0} µs (it counts from the start of the release)")
        need(self, self.tr2 >= 0 and self.tr3 >= 0, "tr2", ">= 0 µs (and tr3 too)")

    @property
    def p0(self) -> float:
        return self.p0_ratio * self.ps

    def material(self, mu: float) -> hd.HealMat:
        return hd.HealMat(density=self.density, k1=self.k1, k2=self.k2, kc=0.0, kt=self.kt, mu=mu,
                          gamma_n=self.gamma_n, gamma_t=self.gamma_t, phi_f=self.phi_f)


@dataclasses.dataclass(frozen=True)
class Stage:
    name: str
    what: str
    setup: callable             # changes the scene when the stage begins
    duration: callable = None   # params -> fixed length [µs]; None: until quiet, at most t_max
    rise: callable = None       # params -> the pressure rise before which it cannot be quiet [µs]
    t_max: callable = None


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
                 hd.BackgroundDamping(gamma_b=p.gamma_b, gamma_br=p.gamma_br), hd.WallController(),
                 hd.NewtonIntegrator(), hd.Recorder()]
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
          duration=lambda p: p.tr1 - p.t0),
    Stage("4b_symmetric", "p0 on all six walls for tr2", symmetrize, duration=lambda p: p.tr2),
    Stage("4c_x_fixed", "x walls fixed, the other four at p0, for tr3", fix_x, duration=lambda p: p.tr3),
)

STAGE_COLUMNS = ("stage", "ended_by", "volume_fraction", "coordination", "coordination_no_rattlers",
                 "coordination_walls", "lx", "ly", "lz", "kinetic_energy", "time", "steps", "stage_time", "stage_steps", "wall_clock_s",
                 "ms_per_step")


# ---- running, saving, resuming --------------------------------------------------------------------

def _write_json(path, data):
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(data, indent=2) + "\n")


def _version():
    from . import __version__

    return __version__


class _Folder:
    """The preparation's folder: params.json, progress.json (what is done, the stage under way),
    the stage states, the checkpoints, stages.csv and the time series."""

    def __init__(self, out, params):
        self.dir = pathlib.Path(out)
        self.dir.mkdir(parents=True, exist_ok=True)
        mine = dataclasses.asdict(params)
        path = self.dir / "params.json"
        if path.exists():
            theirs = json.loads(path.read_text())["params"]
            if theirs != mine:
                diff = {k: (theirs.get(k), v) for k, v in mine.items() if theirs.get(k) != v}
                raise ValueError(f"{self.dir} holds a preparation with other parameters (theirs, these): {diff}; "
                                 "give another --out or the same parameters to resume it")
        else:
            _write_json(path, {"params": mine, "version": _version()})
        self.progress_path = self.dir / "progress.json"
        self.progress = (json.loads(self.progress_path.read_text()) if self.progress_path.exists()
                         else {"done": [], "current": None})

    def state(self, name):
        return self.dir / f"{name}.hdem"

    def checkpoint(self, name):
        return self.dir / f"checkpoint_{name}.hdem"

    def save_progress(self):
        _write_json(self.progress_path, self.progress)

    def write_stages(self):
        import pandas as pd

        with atomic_path(self.dir / "stages.csv") as tmp:
            pd.DataFrame(self.progress["done"], columns=STAGE_COLUMNS).to_csv(tmp, index=False)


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
    checkpoint_s [s of wall-clock between checkpoints] do not change the result."""
    import pandas as pd

    p = TabletParams(n=n, seed=seed, **params)
    folder = _Folder(out, p)
    done = folder.progress["done"]
    if folder.state("tablet").exists() and len(done) == len(STAGES):
        return pd.DataFrame(done, columns=STAGE_COLUMNS)
    s = None
    for k, stage in enumerate(STAGES):
        if k < len(done):
            continue
        current = folder.progress["current"]
        if current is not None and current["stage"] == stage.name and folder.checkpoint(stage.name).exists():
            s = hd.Scene.load(str(folder.checkpoint(stage.name)))  # resume inside the stage
        else:
            if s is None:
                s = hd.Scene.load(str(folder.state(STAGES[k - 1].name))) if k else initial_scene(p)
            stage.setup(s, p)
            current = {"stage": stage.name, "start_step": s.step, "start_time": s.time, "wall_clock_s": 0.0}
            folder.progress["current"] = current
            folder.save_progress()
        s.log = None
        s.threads = threads
        ended = _run_stage(s, stage, p, folder, current, progress, checkpoint_s)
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
        folder.save_progress()
        folder.write_stages()
        folder.checkpoint(stage.name).unlink(missing_ok=True)
        if progress:
            print(f"{stage.name}: ended by {ended} at t = {s.time:.4g} µs: nu = {m['volume_fraction']:.4f}, "
                  f"C = {m['coordination']:.3f}, box {m['lx']:.4f} x {m['ly']:.4f} x {m['lz']:.4f} mm, "
                  f"{steps} steps in {current['wall_clock_s']:.0f} s", flush=True)
    s.save(str(folder.state("tablet")))
    return pd.DataFrame(done, columns=STAGE_COLUMNS)


def load_tablet(folder) -> tuple[hd.Scene, dict]:
    """The prepared tablet of a folder written by `prepare` and its parameters (params.json).
    A missing, unfinished or foreign folder is a ValueError saying which."""
    d = pathlib.Path(folder)
    if not d.is_dir():
        raise ValueError(f"tablet folder {d} does not exist (prepare one: python3 -m healdem prepare --out {d})")
    if not (d / "params.json").exists():
        raise ValueError(f"{d} is not a tablet folder: it has no params.json (written by healdem prepare)")
    if not (d / "tablet.hdem").exists():
        raise ValueError(f"{d}: the preparation is not finished (no tablet.hdem); run prepare on it again to resume")
    params = json.loads((d / "params.json").read_text())["params"]
    s = hd.Scene.load(str(d / "tablet.hdem"))
    if len(s.walls) != 6:
        raise ValueError(f"{d / 'tablet.hdem'} is not a tablet: it has {len(s.walls)} walls, a tablet has six")
    return s, params
