"""Result files that are never half-written (write to a temporary file, then rename), and strict
JSON (a NaN or an infinity, i.e. a value that does not exist, is written as null)."""
from __future__ import annotations

import contextlib
import json
import math
import os
import pathlib
import tempfile

__all__ = ["atomic_path", "exclusive", "json_text", "write_json"]


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path beside ``path``; on success rename it onto ``path``.

    If the body raises, the temporary file is removed and ``path`` is left as it was.
    """
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp" + path.suffix, dir=path.parent)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; results are ordinary files
    try:
        yield pathlib.Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def exclusive(path, what: str):
    """Hold the lock file `path` (``.<folder>.lock`` beside the folder a process writes) while the
    body runs: a second process asking for it meanwhile gets a ValueError naming `what` and the
    holder's pid, at once. The lock is the kernel's (flock), so a killed holder never leaves a
    folder locked; the file is removed when the body ends."""
    import fcntl

    path = pathlib.Path(path)
    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as e:
            raise ValueError(f"{what}: its lock file {path} cannot be made ({e.strerror}); is the folder's parent "
                             "writable?") from None
        # healdem's lock holds its holder's pid, or nothing: a file of that name with anything else is
        # a user's, never truncated nor removed.
        held = os.pread(fd, 64, 0)
        if held.strip() and not held.strip().isdigit():
            os.close(fd)
            raise ValueError(f"{what}: {path} exists and is not healdem's lock file (it holds other data); rename "
                             "it or give another folder")
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
            os.close(fd)
            raise ValueError(f"{what} is being written by another process (pid {holder}) at this moment; wait for "
                             "it to end, then run again (it resumes or returns the result)") from None
        try:
            if os.path.samestat(os.fstat(fd), os.stat(path)):
                break  # the lock file in place, not one its last holder removed as it ended
        except FileNotFoundError:
            pass
        os.close(fd)
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode(), 0)
        yield
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(path)
        os.close(fd)


def lock_beside(folder) -> pathlib.Path:
    """The lock file of a folder a process writes: ``.<name>.lock`` beside it."""
    folder = pathlib.Path(folder)
    return folder.with_name(f".{folder.name}.lock")


def _strict(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _strict(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_strict(v) for v in x]
    return x


def json_text(data, sort_keys: bool = False) -> str:
    """Strict JSON text of `data` (NaN and infinities as null; other non-JSON values as str)."""
    return json.dumps(_strict(data), indent=2, sort_keys=sort_keys, allow_nan=False, default=str) + "\n"


def write_json(path, data, sort_keys: bool = False):
    """`data` as strict JSON into `path`, atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(json_text(data, sort_keys))
