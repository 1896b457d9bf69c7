"""Python conveniences of the C++ Scene: run with a stop condition and a progress bar, and the
recorder's table as a pandas DataFrame. The methods are attached to the compiled classes, so
scenes read back with ``Scene.load`` have them too.
"""
from __future__ import annotations

import sys

from . import _healdem

__all__ = ["run", "frame"]

_FOREVER = 2**62


def run(self, steps: int | None = None, until=None, check_every: int = 1000, progress: bool | None = None):
    """Run the engine list for ``steps`` steps, or until ``until()`` returns True.

    ``until`` (a callable without arguments) is evaluated every ``check_every`` steps: the C++
    loop calls back into Python only then. ``progress``: show a tqdm bar (default: when more
    than 100 000 steps are asked and stderr is a terminal). Ctrl-C stops the run cleanly between
    two steps, leaving a consistent scene.
    """
    if steps is None and until is None:
        raise ValueError("run: give steps, until, or both")
    if steps is not None and (int(steps) != steps or steps < 0):
        raise ValueError(f"steps = {steps} is invalid: must be an integer >= 0")
    if int(check_every) != check_every or check_every < 1:
        raise ValueError(f"check_every = {check_every} is invalid: must be an integer >= 1")
    total = _FOREVER if steps is None else int(steps)
    if progress is None:
        progress = steps is not None and total > 100_000 and sys.stderr.isatty()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=None if steps is None else total, unit="step", unit_scale=True)
    start = self.step

    def poll():
        if bar is not None:
            bar.update(self.step - start - bar.n)
        return bool(until()) if until is not None else False

    try:
        self._run(total, poll if (until is not None or bar is not None) else None, int(check_every))
    finally:
        if bar is not None:
            bar.update(self.step - start - bar.n)
            bar.close()
    return self


def frame(self):
    """The recorded table as a pandas DataFrame (one row per record)."""
    import pandas as pd

    return pd.DataFrame(self.table())


_healdem.Scene.run = run
_healdem.Recorder.frame = frame
