"""Results folders: params.json, series.csv (one row per record), summary.json and
stress_strain.png, written into a temporary folder and renamed into place, so that a results
folder on disk is always complete. ``load_results(path)`` reads one back."""
from __future__ import annotations

import json
import os
import pathlib
import shutil
import subprocess

SUMMARY_KEYS = ("sigma_max_over_sigma0", "strain_at_peak", "elastic_slope", "xi_max", "healing_events", "steps",
                "wall_clock_s", "version")


def version() -> str:
    """The code version: `git describe` of the source tree this package came from, when there is
    one (a build tree), else the package version."""
    from . import __version__

    here = pathlib.Path(__file__).resolve()
    for root in here.parents:
        if (root / ".git").exists() or (root / "CMakeLists.txt").exists():
            try:
                out = subprocess.run(["git", "-C", str(root), "describe", "--always", "--dirty", "--tags"],
                                     capture_output=True, text=True, timeout=10)
                if out.returncode == 0 and out.stdout.strip():
                    return f"{__version__}+{out.stdout.strip()}"
            except (OSError, subprocess.SubprocessError):
                pass
            break
    return __version__


def write_results(path, params: dict, series, summary: dict, figure=None) -> pathlib.Path:
    """Write a results folder atomically: everything into `<path>.tmp.<pid>`, then one rename.
    `series` is a pandas DataFrame, `figure` a matplotlib Figure (saved as stress_strain.png)."""
    path = pathlib.Path(path)
    missing = [k for k in SUMMARY_KEYS if k not in summary]
    if missing:
        raise ValueError(f"summary lacks {missing}")
    tmp = path.with_name(f"{path.name}.tmp.{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    try:
        (tmp / "params.json").write_text(json.dumps(params, indent=2, sort_keys=True) + "\n")
        series.to_csv(tmp / "series.csv", index=False, float_format="%.17g")
        (tmp / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        if figure is not None:
            figure.savefig(tmp / "stress_strain.png", dpi=120)
        if path.exists():
            shutil.rmtree(path)
        os.replace(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return path


def load_results(path):
    """(series as a pandas DataFrame, summary as a dict, with its parameters under 'params') of a
    results folder; a ValueError naming what is missing otherwise."""
    import pandas as pd

    path = pathlib.Path(path)
    for name in ("series.csv", "summary.json", "params.json"):
        if not (path / name).is_file():
            raise ValueError(f"{path} is not a results folder: it has no {name}")
    summary = json.loads((path / "summary.json").read_text())
    summary["params"] = json.loads((path / "params.json").read_text())
    return pd.read_csv(path / "series.csv", float_precision="round_trip"), summary
