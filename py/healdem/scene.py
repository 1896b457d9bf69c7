"""Python conveniences of the C++ Scene: run with a stop condition and a progress bar, the live
engine list, and the recorder's table as a pandas DataFrame. The methods are attached to the
compiled classes, so scenes read back with ``Scene.load`` have them too.
"""
from __future__ import annotations

import collections.abc
import sys

from . import _healdem

__all__ = ["EngineList", "run", "frame"]

_FOREVER = 2**62


class EngineList(collections.abc.MutableSequence):
    """A scene's engine list, live: ``append``, ``insert``, ``del``, item assignment and ``+=``
    change the scene's list at once (each edit sets the whole list, so it is checked as a whole:
    only healdem engines, no edits during a run). Compares equal to a list of the same engines.
    """

    def __init__(self, scene):
        self._scene = scene

    def _items(self):
        return self._scene._engines

    def __len__(self):
        return len(self._items())

    def __getitem__(self, k):
        return self._items()[k]

    def __setitem__(self, k, engine):
        items = self._items()
        items[k] = engine
        self._scene._engines = items

    def __delitem__(self, k):
        items = self._items()
        del items[k]
        self._scene._engines = items

    def insert(self, k, engine):
        items = self._items()
        items.insert(k, engine)
        self._scene._engines = items

    def __eq__(self, other):
        return isinstance(other, collections.abc.Sequence) and list(self) == list(other)

    def __repr__(self):
        return repr(self._items())


def _get_engines(self):
    """The engine list, run in order every step (an EngineList: edits act on the scene)."""
    return EngineList(self)


def _set_engines(self, engines):
    if not isinstance(engines, collections.abc.Iterable):
        raise TypeError(f"scene.engines = {engines!r} is invalid: must be a list of healdem engines")
    self._engines = list(engines)


def run(self, steps: int | None = None, until=None, check_every: int = 1000, progress: bool | None = None):
    """Run the engine list for ``steps`` steps, or until ``until()`` returns True.

    ``until`` (a callable without arguments) is evaluated every ``check_every`` steps: the C++
    loop calls back into Python only then. ``progress``: show a tqdm bar (default: when more
    than 100 000 steps are asked and stderr is a terminal). Ctrl-C stops the run cleanly between
    two steps, leaving a consistent scene. A run that becomes unstable (a non-finite position, a
    particle outside the walls) raises ``healdem.UnstableRunError`` at that step.
    """
    if steps is None and until is None:
        raise ValueError("run: give steps, until, or both")
    if steps is not None and (int(steps) != steps or steps < 0):
        raise ValueError(f"steps = {steps} is invalid: must be an integer >= 0")
    if until is not None and not callable(until):
        raise TypeError(f"until = {until!r} is invalid: must be a callable without arguments returning True to stop "
                        "(e.g. until=lambda: scene.time > 0.5)")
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
_healdem.Scene.engines = property(_get_engines, _set_engines, doc=_get_engines.__doc__)
_healdem.Recorder.frame = frame
