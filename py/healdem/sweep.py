"""Sweeps: a set of compressions, and the tablets they need, run on local cores or a Dask cluster.

    import healdem
    table = healdem.sweep.run("SWEEP", tablet="scripts/data/tablet_1728",
                              grid={"healing": ["local"], "alpha": [-0.2, 0.5, 0.9], "tau_d": [0.004, 2.0]})
    table = healdem.sweep.run("SWEEP", prepare={"n": 1728}, grid={"seed": [1, 2, 3], "healing": ["none", "local"]})
    table = healdem.load_sweep("SWEEP")          # the same table, a pandas DataFrame

A run is a tablet (an existing folder, or preparation parameters: any `TabletParams` field) and
compression parameters (any `CompressionParams` field). The runs are a product of `grid` values,
and/or `zipped` lists (one run per position), and/or `rows` (a table, e.g. a CSV file's records),
on top of the `fixed` values. Runs that need the same tablet share it: it is prepared once, in
SWEEP/tablets/, before them. Each run has its own folder SWEEP/runs/<key>-<hash>/ (a readable key of
its varied parameters and a hash of all of them) with the results folder of the compression
(`result/`) and `status.json`. Running the same sweep again skips completed runs and resumes
interrupted ones from their checkpoints; adding values runs only the new runs. A failing run
records its error and traceback in its folder and in the table; the others go on.

Runs execute through a `concurrent.futures.Executor`: a local pool of single-threaded processes (one
per core by default) or, given `scheduler` ("tcp://host:8786"), a Dask `distributed` client's
executor (doc/sweeps.md). SWEEP/sweep.csv, one row per run (its parameters as params.json names
them, the summary, status, folder), is rewritten atomically as each run ends.
"""
from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import itertools
import json
import math
import os
import pathlib
import signal
import sys
import threading
import time
import traceback

from . import compression
from . import tablet as _tablet
from .io import atomic_path, write_json
from .results import check_writable, is_results, read_json, read_table

__all__ = ["expand", "plan", "run", "load_sweep", "SweepFailed"]

TABLET_FIELDS = tuple(f.name for f in dataclasses.fields(_tablet.TabletParams))
COMPRESSION_FIELDS = tuple(f.name for f in dataclasses.fields(compression.CompressionParams))
SUMMARY_COLUMNS = ("sigma_max_over_sigma0", "strain_at_peak", "elastic_slope", "xi_max", "healing_events",
                   "detections", "healed_particles", "steps", "time_step", "wall_clock_s", "ms_per_step", "version")
# Counts, written as integers even where a run has none yet (the table in memory keeps floats, NaN there).
COUNT_COLUMNS = ("healing_events", "detections", "healed_particles", "steps")


class SweepFailed(RuntimeError):
    """Some runs of a sweep failed (the others completed); .failed names their folders."""

    def __init__(self, failed):
        self.failed = failed
        super().__init__(f"{len(failed)} run(s) failed: " + ", ".join(str(f) for f in failed) +
                         " (status.json in each says why)")


# ---- the runs ---------------------------------------------------------------------------------

def _where(name: str) -> tuple[str, str]:
    """('tablet' or 'compression', field) of a sweep parameter: a compression field by its name, a
    tablet field by its name or as tablet.NAME (dt is both: dt is the compression's, tablet.dt the
    preparation's)."""
    part, dot, field = name.rpartition(".")
    if dot and part in ("tablet", "compression"):
        fields = TABLET_FIELDS if part == "tablet" else COMPRESSION_FIELDS
        if field in fields:
            return part, field
    elif name in COMPRESSION_FIELDS:
        return "compression", name
    elif name in TABLET_FIELDS:
        return "tablet", name
    raise ValueError(f"{name!r} is not a parameter of a sweep: must be one of the tablet's "
                     f"({', '.join(TABLET_FIELDS)}; tablet.NAME for one the compression has too) or the "
                     f"compression's ({', '.join(COMPRESSION_FIELDS)})")


def _field_type(name):
    part, field = _where(name)
    cls = _tablet.TabletParams if part == "tablet" else compression.CompressionParams
    f = next(f for f in dataclasses.fields(cls) if f.name == field)
    return f.type if isinstance(f.type, str) else f.type.__name__


def parse_value(name: str, text: str):
    """A value given as text (the command line, a CSV cell), as its parameter's type."""
    kind = _field_type(name)
    if kind == "bool":
        word = str(text).strip().lower()
        if word not in ("true", "false", "1", "0"):
            raise ValueError(f"{name} = {text!r} is invalid: must be true or false (or 1, 0)")
        return word in ("true", "1")
    try:
        if kind == "int":
            value = float(text)
            if value != int(value):
                raise ValueError
            return int(value)
        return float(text) if kind == "float" else str(text).strip()
    except ValueError:
        raise ValueError(f"{name} = {text!r} is invalid: must be {'an integer' if kind == 'int' else 'a number'}") \
            from None


def expand(grid=None, zipped=None, rows=None, fixed=None) -> list[dict]:
    """The runs' parameters: every combination of the `grid` values, times the `zipped` lists taken
    position by position (all of one length), times the `rows` (dicts), each on top of `fixed`.
    Values given as strings are converted to their parameter's type; an unknown name is refused."""
    grid, zipped, fixed = dict(grid or {}), dict(zipped or {}), dict(fixed or {})
    lengths = {len(v) for v in zipped.values()}
    if len(lengths) > 1:
        raise ValueError(f"zipped lists of unequal lengths: { {k: len(v) for k, v in zipped.items()} }")
    parts = [[dict(zip(grid, combo)) for combo in itertools.product(*grid.values())]]
    if zipped:
        parts.append([dict(zip(zipped, values)) for values in zip(*zipped.values())])
    if rows is not None:
        parts.append([dict(r) for r in rows])
    out = []
    for combo in itertools.product(*parts):
        params = {}
        for part in combo:  # the varied names first (the table's first columns), then the fixed
            params.update(part)
        params.update({k: v for k, v in fixed.items() if k not in params})
        out.append({k: parse_value(k, v) if isinstance(v, str) else v for k, v in params.items()})
    for params in out:
        for name in params:
            _field_type(name)
    return out


def _hash(data) -> str:
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()[:10]


def _key(params: dict, varied) -> str:
    words = [f"{k}={params[k]:g}" if isinstance(params[k], float) else f"{k}={params[k]}" for k in varied]
    text = "_".join(words) or "run"
    return "".join(c if c.isalnum() or c in "=.-_+" else "-" for c in text)[:80]


def _folder(parent: pathlib.Path, key: str, digest: str) -> pathlib.Path:
    """A run's or tablet's folder, <key>-<digest>: the one already there with this digest, whatever
    its key (which names what varies in the command that made it), so that a narrower command
    finds what an earlier one ran instead of running it again."""
    return next(iter(sorted(parent.glob(f"*-{digest}"))), parent / f"{key}-{digest}")


@dataclasses.dataclass
class Run:
    """One compression of a sweep: its folder, its tablet's folder, its parameters."""

    key: str
    folder: pathlib.Path
    tablet: pathlib.Path
    tablet_params: dict | None      # None: an existing tablet folder
    compression: dict
    params: dict                    # every parameter the user gave, by name (the table's columns)

    @property
    def result(self) -> pathlib.Path:
        return self.folder / "result"


def plan(out, runs: list[dict], tablet_folder=None, prepare=None) -> list[Run]:
    """The runs of a sweep in folder `out`: each parameter dict split into the tablet's and the
    compression's, the tablets to prepare named by their parameters (one per distinct set)."""
    out = pathlib.Path(out).absolute()  # jobs may run in another folder (a Dask worker)
    if tablet_folder is not None and prepare is not None:
        raise ValueError("give a tablet folder or preparation parameters, not both")
    prepare = {(f"tablet.{k}" if k in COMPRESSION_FIELDS else k): v for k, v in (prepare or {}).items()}
    prepare = {k: parse_value(k, v) if isinstance(v, str) else v for k, v in prepare.items()}
    varied = [k for k in dict.fromkeys(k for r in runs for k in r) if len({json.dumps(r.get(k)) for r in runs}) > 1]
    plans = []
    for params in runs:
        where = {k: _where(k) for k in {**prepare, **params}}
        tab = {where[k][1]: v for k, v in {**prepare, **params}.items() if where[k][0] == "tablet"}
        com = {where[k][1]: v for k, v in params.items() if where[k][0] == "compression"}
        if tablet_folder is not None:
            if tab:
                raise ValueError(f"tablet parameters {sorted(tab)} given with an existing tablet folder "
                                 f"({tablet_folder}): give preparation parameters instead of the folder to vary them")
            folder, tab_params = pathlib.Path(tablet_folder).resolve(), None
            ident = {"tablet_folder": str(folder)}
        else:
            full = dataclasses.asdict(_tablet.TabletParams(**tab))  # checked now, with its defaults
            tab_params = {k: full[k] for k in tab}
            key = _key(tab, [k for k in tab if k in varied or f"tablet.{k}" in varied]) or "tablet"
            ident = {"tablet": _tablet.identity_params(full)}
            folder = _folder(out / "tablets", key, _hash(ident["tablet"]))
        full_com = dataclasses.asdict(compression.CompressionParams(**com))  # checked now
        key = _key(params, [k for k in varied if k in params])
        plans.append(Run(key, _folder(out / "runs", key, _hash({**ident, **compression.identity(full_com)})), folder,
                         tab_params, com, {**params, **{k: v for k, v in prepare.items() if k not in params}}))
    return plans


# ---- the jobs (run in worker processes) -------------------------------------------------------

_busy = False      # whether this worker is inside a job (a stop request interrupts it there)
_stopping = False  # a stop was requested: the job in hand saves its state, later ones do not start


def _stop(signum, frame):
    # The first request only: a second one (a batch system signals every process, and the sweep
    # signals its workers too) would interrupt the job while it saves its checkpoint or writes
    # its status, leaving "running" (seen in the stop tests).
    global _stopping
    if _stopping:
        return
    _stopping = True
    if _busy:
        raise KeyboardInterrupt  # the job saves its checkpoint on the way out, then returns


def _worker_init():
    """A local worker: Ctrl-C goes to the sweep, which asks the workers to stop with SIGTERM."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _stop)


def _status(folder, **status):
    folder = pathlib.Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    write_json(folder / "status.json", status)
    return status


def _job(kind, folder, *args, checkpoint_s=300):
    """One job, never raising: prepare a tablet or run a compression; returns its status. A worker
    asked to stop returns: it never exits by itself, since the pool, finding a worker gone, would
    signal the others while they save their runs (and the sweep's wait for them would race with
    the pool's own)."""
    global _busy
    started = time.monotonic()
    try:
        _busy = True  # inside the try: a stop that lands from here on is handled below
        if _stopping:
            return {"status": "not started"}  # queued before the stop: its folder left as it was
        if kind == "prepare":
            _tablet.prepare(folder, progress=False, checkpoint_s=checkpoint_s, **args[0])
            _busy = False
            return {"status": "done", "wall_clock_s": time.monotonic() - started}
        tablet_folder, params = args
        _status(folder, status="running", pid=os.getpid(), started=time.strftime("%Y-%m-%d %H:%M:%S"))
        _, summary = compression.compress(tablet_folder, pathlib.Path(folder) / "result", progress=False,
                                          checkpoint_s=checkpoint_s, **params)
        _busy = False  # complete: a stop from here on lets its status be written
        return _status(folder, status="done", wall_clock_s=summary["wall_clock_s"], steps=summary["steps"])
    except KeyboardInterrupt:
        return _status(folder, status="interrupted") if kind == "compress" else {"status": "interrupted"}
    except Exception as e:  # noqa: BLE001  (a run's failure is data: recorded, the sweep goes on)
        status = {"status": "failed", "error": f"{type(e).__name__}: {e}", "traceback": traceback.format_exc()}
        return _status(folder, **status) if kind == "compress" else status
    finally:
        _busy = False


# ---- the sweep ----------------------------------------------------------------------------------

@contextlib.contextmanager
def _lock(out: pathlib.Path):
    """One sweep process per folder at a time."""
    import fcntl

    out.mkdir(parents=True, exist_ok=True)
    with open(out / ".lock", "a+") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            f.seek(0)
            raise ValueError(f"{out} is in use by another sweep (pid {f.read().strip() or '?'}); wait for it "
                             "or give another --out") from None
        f.truncate(0)
        f.write(str(os.getpid()))
        f.flush()
        yield


def _executor(workers, scheduler):
    if scheduler is None:
        import concurrent.futures as cf
        import multiprocessing as mp

        # spawn: a forked child of a process that ran OpenMP threads may hang in their runtime.
        return cf.ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn"), initializer=_worker_init), None
    try:
        import distributed
    except ImportError:
        raise ValueError("scheduler given but Dask's distributed is not installed "
                         "(apt-get install python3-distributed)") from None
    client = scheduler if isinstance(scheduler, distributed.Client) else distributed.Client(scheduler)
    return client.get_executor(pure=False), client


def run(out, runs=None, tablet=None, prepare=None, grid=None, zipped=None, rows=None, fixed=None,
        workers: int | None = None, scheduler=None, progress: bool = True, checkpoint_s: float = 300):
    """Run (or resume) a sweep in folder `out`; returns its table (a pandas DataFrame, also
    SWEEP/sweep.csv). `runs`: parameter dicts (else made by `expand(grid, zipped, rows, fixed)`);
    `tablet`: an existing tablet folder, or `prepare`: preparation parameters for the tablets;
    `workers`: local processes (default: the cores), `scheduler`: a Dask scheduler address or
    Client instead. Raises SweepFailed at the end if any run failed; KeyboardInterrupt if stopped."""
    out = pathlib.Path(out).absolute()
    if runs is None:
        runs = expand(grid, zipped, rows, fixed)
    if not runs:
        raise ValueError("the sweep has no runs (give --grid, --zip or --table values)")
    if tablet is None and prepare is None:
        raise ValueError("give a tablet folder (tablet=..., --tablet) or preparation parameters (prepare=..., --prepare)")
    workers = workers or os.cpu_count() or 1
    if not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers = {workers!r} is invalid: must be an integer >= 1")
    _tablet.run_options(1, checkpoint_s)
    plans = plan(out, runs, tablet, prepare)
    check_writable(out, ours=lambda d: (d / "sweep.json").exists() or (d / ".lock").exists(), what="sweep folder")
    if tablet is not None:
        _tablet.load_tablet(tablet)  # a missing or unfinished tablet: refused before anything runs
    with _lock(out):
        _save_plan(out, plans)
        planned = {r.folder.name for r in plans}
        earlier = [d for d in (out / "runs").glob("*") if d.is_dir() and d.name not in planned]
        if earlier and progress:
            print(f"healdem sweep: {len(earlier)} run(s) of earlier commands in {out / 'runs'} are not in this "
                  "command's table (sweep.csv); a command naming them again brings them back", file=sys.stderr)
        return _execute(out, plans, workers, scheduler, progress, checkpoint_s)


def _save_plan(out, plans):
    write_json(out / "sweep.json", [{"folder": str(r.folder.relative_to(out)), "tablet": str(r.tablet),
                                     "params": r.params} for r in plans])


def _execute(out, plans, workers, scheduler, progress, checkpoint_s):
    import concurrent.futures as cf

    status = {r.folder: ("done" if is_results(r.result) else "waiting") for r in plans}
    tablets = {r.tablet: r.tablet_params for r in plans}
    ready = {t for t, p in tablets.items() if p is None or (t / "tablet.hdem").exists()}
    pool, client = _executor(workers, scheduler)
    futures = {}
    bar = _Bar(plans, status, progress, _slots(workers, client))
    previous = _terminate_as_interrupt()
    try:
        for t in tablets:
            if t not in ready and any(status[r.folder] != "done" for r in plans if r.tablet == t):
                futures[pool.submit(_job, "prepare", str(t), tablets[t], checkpoint_s=checkpoint_s)] = ("tablet", t)

        def submit_runs():
            for r in plans:
                if status[r.folder] == "waiting" and r.tablet in ready:
                    status[r.folder] = "queued"
                    futures[pool.submit(_job, "compress", str(r.folder), str(r.tablet), r.compression,
                                        checkpoint_s=checkpoint_s)] = ("run", r)

        submit_runs()
        bar.update()
        while futures:
            done, _ = cf.wait(list(futures), timeout=5.0, return_when=cf.FIRST_COMPLETED)
            for f in done:
                kind, what = futures.pop(f)
                result = f.result()
                if result["status"] in ("interrupted", "not started"):  # a worker was asked to stop
                    raise KeyboardInterrupt
                if kind == "tablet":
                    if result["status"] == "done":
                        ready.add(what)
                    else:
                        for r in plans:
                            if r.tablet == what and status[r.folder] == "waiting":
                                status[r.folder] = "failed"
                                _status(r.folder, status="failed", error=f"tablet {what}: {result['error']}",
                                        traceback=result["traceback"])
                else:
                    status[what.folder] = result["status"]
                    bar.finished(what, result)
                write_table(out, plans)
            submit_runs()
            bar.update()
    except KeyboardInterrupt:
        _stop_workers(pool, futures, client)
        write_table(out, plans)
        bar.close()
        raise
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
        pool.shutdown(wait=True)
        if client is not None and isinstance(scheduler, str):
            client.close()
    bar.close()
    table = write_table(out, plans)
    failed = [r.folder for r in plans if status[r.folder] == "failed"]
    if failed:
        raise SweepFailed(failed)
    return table


def _slots(workers, client):
    """How many runs execute at once: the local workers, or the Dask cluster's threads."""
    if client is not None:
        return max(1, sum(client.nthreads().values()))
    return workers or os.cpu_count() or 1


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def _terminate_as_interrupt():
    """`kill` (SIGTERM) stops the sweep as Ctrl-C does: the workers save their runs' checkpoints
    and the command exits in one line (by default the sweep would die alone and leave its workers
    running their runs to the end). Returns the handler it replaced, or None off the main thread."""
    if threading.current_thread() is not threading.main_thread():
        return None
    return signal.signal(signal.SIGTERM, _interrupt)


def _stop_workers(pool, futures, client):
    """Ctrl-C: queued runs cancelled, running ones asked to stop (each saves its checkpoint and
    writes its status, then returns), and waited for; a worker not done within a minute is killed."""
    import concurrent.futures as cf

    for f in futures:
        f.cancel()
    if client is not None:
        return  # Dask: queued runs are cancelled; running ones finish on the cluster
    procs = list(getattr(pool, "_processes", {}).values())
    for p in procs:
        with contextlib.suppress(ProcessLookupError):
            os.kill(p.pid, signal.SIGTERM)
    _, late = cf.wait([f for f in futures if not f.cancelled()], timeout=60)
    if late:
        for p in procs:
            p.kill()


class _Bar:
    """Runs done / running / failed / total, and the time left from the measured ms/step.
    Submitted runs are "queued"; as many of them as there are slots run at once."""

    def __init__(self, plans, status, progress, slots):
        self.plans, self.status, self.slots = plans, status, slots
        self.ms = []  # ms per step of the runs finished here
        self.bar = None
        if progress:
            from tqdm import tqdm

            self.bar = tqdm(total=len(plans), desc="sweep", unit="run", mininterval=1.0,
                            bar_format="{desc}: {n}/{total} runs |{bar}| [{elapsed}{postfix}]")

    def finished(self, run, result):
        if result["status"] == "done" and result.get("steps"):
            self.ms.append(1e3 * result["wall_clock_s"] / result["steps"])

    def update(self):
        if self.bar is None:
            return
        counts = {k: sum(1 for v in self.status.values() if v == k) for k in ("done", "queued", "failed")}
        running = min(counts["queued"], self.slots)
        waiting = [r for r in self.plans if self.status[r.folder] in ("waiting", "queued")]
        preparing = len({r.tablet for r in self.plans if self.status[r.folder] == "waiting"})
        left = ""
        if self.ms and waiting:
            ms = sorted(self.ms)[len(self.ms) // 2]
            remaining = sum(max(0.0, _expected_steps(r) - _steps_done(r)) for r in waiting)
            left = f", about {_duration(ms * remaining / 1e3 / min(self.slots, len(waiting)))} left at {ms:.3g} ms/step"
        self.bar.n = counts["done"] + counts["failed"]
        queued = f", {counts['queued'] - running} queued" if counts["queued"] > running else ""
        tablets = f", {preparing} tablet(s) preparing" if preparing and not running else ""
        self.bar.set_postfix_str(f"{counts['done']} done, {running} running{queued}, {counts['failed']} failed"
                                 f"{tablets}{left}", refresh=True)

    def close(self):
        if self.bar is not None:
            self.update()
            self.bar.close()
            self.bar = None


def _duration(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 120 else f"{seconds / 60:.0f} min" if seconds < 7200 else \
        f"{seconds / 3600:.1f} h"


_TABLETS = {}  # tablet folder -> (L0 [mm], dt [µs], tc [µs]), read once


def _steps_done(r: Run) -> float:
    """Steps an interrupted or running compression had at its last checkpoint (0 without one)."""
    try:
        return float(read_json(r.result.with_name(r.result.name + ".partial") / "progress.json").get("steps_done", 0))
    except (OSError, ValueError):
        return 0.0


def _expected_steps(r: Run) -> float:
    """Steps a compression takes to its strain (the cosine motion inverted, L0 from its tablet;
    0 while its tablet is not prepared)."""
    p = compression.CompressionParams(**r.compression)
    if r.tablet not in _TABLETS:
        try:
            s, _ = _tablet.load_tablet(r.tablet)
        except (ValueError, RuntimeError, OSError):
            return 0.0
        _TABLETS[r.tablet] = (s.wall("x+").position - s.wall("x-").position, s.dt, s.time_step()["tc"])
    length, dt, tc = _TABLETS[r.tablet]
    dt = compression.run_dt(p, dt, tc)
    x = min(2.0, p.strain * length / p.a_cos)  # ε = (a_cos/L0)(1 − cos(2π t/τcos))
    return p.tau_cos / (2 * math.pi) * math.acos(1 - x) / dt


# ---- the table ----------------------------------------------------------------------------------

def write_table(out, plans):
    """SWEEP/sweep.csv from the runs' folders: parameters, summary, status, folder."""
    import pandas as pd

    out = pathlib.Path(out)
    rows = []
    for r in plans:
        row = dict(r.params)
        if is_results(r.result):
            summary = read_json(r.result / "summary.json")
            row.update({k: summary.get(k) for k in SUMMARY_COLUMNS}, status="done", error="")
        else:
            st = read_json(r.folder / "status.json") if (r.folder / "status.json").exists() else {"status": "waiting"}
            row.update({k: None for k in SUMMARY_COLUMNS}, status=st["status"], error=st.get("error", ""))
        row["folder"] = str(r.folder.relative_to(out))
        rows.append(row)
    names = list(dict.fromkeys(k for r in rows for k in r))
    varied = [k for k in names if k in plans[0].params and len({json.dumps(r.get(k)) for r in rows}) > 1]
    params = varied + [k for k in names if k in plans[0].params and k not in varied]
    table = pd.DataFrame(rows, columns=params + [k for k in names if k not in params])
    written = table.astype({c: "Int64" for c in COUNT_COLUMNS if c in table})
    with atomic_path(out / "sweep.csv") as tmp:
        written.to_csv(tmp, index=False)
    return table


def load_sweep(out):
    """SWEEP/sweep.csv as a pandas DataFrame (one row per run)."""
    path = pathlib.Path(out) / "sweep.csv"
    if not path.is_file():
        raise ValueError(f"{out} is not a sweep folder: it has no sweep.csv")
    return read_table(path, columns=("status", "folder"), keep_default_na=True)
