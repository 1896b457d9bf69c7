#!/usr/bin/python3
"""Writes doc/parameters.md from the field tables of the installed (or just built) healdem:
    /usr/bin/python3 scripts/doc_parameters.py [--check]
--check exits 1 if the file differs from what the tables give (tests/python/test_docs.py)."""
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "build" / "python"))
import healdem  # noqa: E402

HEAD = """# Parameters

Every parameter of healdem's materials, walls, schedules and engines, generated from the field
tables in C++ (`pkg/core/Fields.hpp`): each parameter is registered once, with its default, unit,
valid range and doc, and that one line drives the Python keyword arguments and properties, the
validation message, the repr, the state file (by name) and this page. In Python:
`healdem.parameters.table()` (a pandas DataFrame). Regenerate with
`/usr/bin/python3 scripts/doc_parameters.py`.

"Set by": *parameter*: a keyword argument and a writable property (checked when set: an invalid
value raises `ValueError` naming it and the valid range, and the object keeps its old value);
*constructor*: a keyword argument, then read-only; *read-only*: set by a method (`Wall.set_pressure`,
the `Schedule` constructors) or by the run.

"""


def text():
    return HEAD + healdem.parameters.markdown()


if __name__ == "__main__":
    path = ROOT / "doc" / "parameters.md"
    if "--check" in sys.argv:
        sys.exit(0 if path.read_text() == text() else 1)
    tmp = path.with_suffix(".md.tmp")
    tmp.write_text(text())
    tmp.replace(path)
    print(f"wrote {path}")
