"""Results folders: params.json, series.csv (one row per record), summary.json, log.txt and
stress_strain.png, written into a temporary folder and renamed into place, so that a results
folder on disk is always complete. ``load_results(path)`` reads one back."""
from __future__ import annotations

import json
import os
import pathlib
import re
import shutil
import tempfile

from .io import json_text

SUMMARY_KEYS = ("sigma_max_over_sigma0", "strain_at_peak", "elastic_slope", "xi_max", "healing_events", "steps",
                "wall_clock_s", "version")


def version() -> str:
    """The engine's version: the package version and the commit its build was made from
    (`git describe`, recorded by the build in _build.py; 'unknown' for a source without git)."""
    from . import __version__

    try:
        from ._build import COMMIT
    except ImportError:  # the sources run without a build (never the installed package)
        COMMIT = "unknown"
    return f"{__version__}+{COMMIT}"


def is_results(path) -> bool:
    """Whether `path` is a complete results folder (healdem's: summary.json and series.csv)."""
    path = pathlib.Path(path)
    return (path / "summary.json").is_file() and (path / "series.csv").is_file()


# The temporary of an interrupted atomic write (io.atomic_path: mkstemp's ".<name>.XXXXXXXX.tmp<suffix>").
_INTERRUPTED_WRITE = re.compile(r"^\..+\.[a-z0-9_]{8}\.tmp(\.\w+)?$")


def _only_interrupted_writes(path: pathlib.Path) -> bool:
    """Whether every entry of the folder is the temporary of a healdem write that was killed (a kill
    during the first write into a new folder leaves just that): such a folder counts as empty."""
    return all(_INTERRUPTED_WRITE.match(e.name) and e.is_file() for e in path.iterdir())


def check_writable(path, ours=is_results, what="results folder"):
    """Refuse, before anything is written, an `out` healdem may not write: a file, a non-empty
    folder that `ours(path)` does not recognise as what healdem writes there (a user's folder, a
    tablet given as a results folder), or a place that cannot be created. A ValueError naming the
    path and why."""
    path = pathlib.Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f"{what} {path}: it is a file, not a folder; give another --out")
    if path.is_dir() and not _only_interrupted_writes(path) and not ours(path):
        raise ValueError(f"{what} {path} is not empty and holds no {what} of healdem's: healdem never deletes "
                         "what it did not write; give an empty or a new folder")
    parent = next((q for q in [path, *path.parents] if q.exists()), None)
    if parent is None or not parent.is_dir():
        raise ValueError(f"{what} {path}: {parent} is not a folder, so it cannot be created")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ValueError(f"{what} {path}: {parent} is not writable")


def write_results(path, params: dict, series, summary: dict, figure=None, log: str = "", folders=()) -> pathlib.Path:
    """Write a results folder atomically: everything into a fresh temporary folder beside it, then
    one rename. `series` is a pandas DataFrame, `figure` a matplotlib Figure (saved as
    stress_strain.png), `log` the run's log (log.txt), `folders` moved into it (VTK snapshots). A
    folder already at `path` is replaced only
    if it is empty or a results folder (check_writable)."""
    path = pathlib.Path(path)
    missing = [k for k in SUMMARY_KEYS if k not in summary]
    if missing:
        raise ValueError(f"summary lacks {missing}")
    check_writable(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = pathlib.Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent))
    try:
        (tmp / "params.json").write_text(json_text(params, sort_keys=True))
        series.to_csv(tmp / "series.csv", index=False, float_format="%.17g")
        (tmp / "summary.json").write_text(json_text(summary, sort_keys=True))
        (tmp / "log.txt").write_text(log)
        if figure is not None:
            figure.savefig(tmp / "stress_strain.png", dpi=120)
        for folder in folders:
            shutil.copytree(folder, tmp / pathlib.Path(folder).name)
        os.chmod(tmp, 0o777 & ~_umask())  # mkdtemp makes 0700; results are ordinary folders
        if path.exists():
            old = path.with_name(f".{path.name}.old.{os.getpid()}")
            os.replace(path, old)
            os.replace(tmp, path)
            shutil.rmtree(old)
        else:
            os.replace(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def read_json(path) -> dict:
    """A JSON object healdem wrote; a ValueError naming the file if it is unreadable, corrupt or
    not an object (a file of someone else's)."""
    path = pathlib.Path(path)
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ValueError(f"{path} is unreadable or corrupt ({e}); remove it or the folder holding it") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path} is corrupt or not healdem's: it holds a JSON {type(data).__name__}, not an object; "
                         "remove it or the folder holding it")
    return data


def read_table(path, columns=(), **kw):
    """A CSV table healdem wrote (series.csv, sweep.csv) as a pandas DataFrame; a ValueError naming
    the file if it is unreadable, empty, cut short (healdem's tables end with a newline, so a
    copy cut mid-row is caught) or lacks one of `columns`."""
    import pandas as pd

    path = pathlib.Path(path)
    try:
        with open(path, "rb") as f:
            f.seek(0, os.SEEK_END)
            size = f.tell()
            f.seek(max(size - 1, 0))
            last = f.read(1)
        if size == 0 or last != b"\n":
            raise ValueError("it is empty" if size == 0 else "it is cut short (its last row has no end of line)")
        table = pd.read_csv(path, float_precision="round_trip", **kw)
    except (OSError, ValueError) as e:  # pandas' parser and decoding errors are ValueErrors
        raise ValueError(f"{path} is unreadable or corrupt ({' '.join(str(e).split())}); remove it or the folder "
                         "holding it") from None
    missing = [c for c in columns if c not in table.columns]
    if missing:
        raise ValueError(f"{path} is not a table of healdem's: it has no column {', '.join(missing)}")
    return table


def load_results(path):
    """(series as a pandas DataFrame, summary as a dict, with its parameters under 'params') of a
    results folder; a ValueError naming what is missing or corrupt otherwise."""
    path = pathlib.Path(path)
    if not path.is_dir():
        raise ValueError(f"results folder {path} does not exist" if not path.exists() else
                         f"{path} is a file, not a results folder")
    for name in ("series.csv", "summary.json", "params.json"):
        if not (path / name).is_file():
            raise ValueError(f"{path} is not a results folder: it has no {name}")
    summary = read_json(path / "summary.json")
    summary["params"] = read_json(path / "params.json")
    return read_table(path / "series.csv", columns=("step", "strain", "stress")), summary
