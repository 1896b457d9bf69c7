"""Every parameter of healdem's materials, walls, schedules and engines, from their field tables
(pkg/core/Fields.hpp: each parameter is registered once, in C++, with its default, unit, valid
range and doc). ``table()`` gives them as a pandas DataFrame, ``markdown()`` as the tables of
doc/parameters.md (``/usr/bin/python3 scripts/doc_parameters.py`` writes that file)."""
from . import _healdem

#: The classes with parameters, in the order the docs list them.
CLASSES = ("HealMat", "Wall", "Schedule", "Collider", "InteractionLoop", "BackgroundDamping", "HealingEngine", "Recorder")

COLUMNS = ("name", "type", "default", "unit", "valid", "access", "doc")


def rows():
    """One dict per parameter: class, name, type, default (its repr), unit, valid, access, doc."""
    return [dict(cls=cls, **field) for cls in CLASSES for field in getattr(_healdem, cls)._fields]


def field(cls: str, name: str) -> dict:
    """The field table's row of parameter `name` of class `cls`, its default as a Python value."""
    import ast

    for f in getattr(_healdem, cls)._fields:
        if f["name"] == name:
            return {**f, "value": ast.literal_eval(f["default"])}
    raise KeyError(f"{cls} has no parameter {name!r}")


def names(cls: str) -> tuple:
    """The parameter names of class `cls`, in its table's order."""
    return tuple(f["name"] for f in getattr(_healdem, cls)._fields)


def table():
    """The parameters as a pandas DataFrame (one row each)."""
    import pandas as pd

    return pd.DataFrame(rows(), columns=("cls",) + COLUMNS)


def markdown():
    """Markdown tables, one per class: what doc/parameters.md holds."""
    out = []
    for cls in CLASSES:
        out += [f"## `{cls}`", "", "| parameter | type | default | unit | valid | set by | meaning |",
                "|---|---|---|---|---|---|---|"]
        for f in getattr(_healdem, cls)._fields:
            valid = f["valid"].replace("|", "\\|")
            out.append(f"| `{f['name']}` | {f['type']} | `{f['default']}` | {f['unit'] or '-'} | {valid} | "
                       f"{f['access']} | {f['doc']} |")
        out.append("")
    return "\n".join(out)
