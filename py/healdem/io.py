"""Result files that are never half-written (write to a temporary file, then rename), and strict
JSON (a NaN or an infinity, i.e. a value that does not exist, is written as null)."""
from __future__ import annotations

import contextlib
import json
import math
import os
import pathlib
import tempfile

__all__ = ["atomic_path", "json_text", "write_json"]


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
