"""Named settings of a compression, chosen from the accuracy-cost study (doc/accuracy-cost.md):
`paper`, Herbst & Luding's own; `fast`, the economies whose errors stay below the scatter between
independently prepared tablets. A preset gives defaults: any parameter given beside it wins.

    compress("tablet/", "run/", **preset("fast", healing="local"))
    python3 -m healdem compress --tablet DIR --out RUN --preset fast --healing local
    python3 -m healdem sweep ... --preset fast
"""
from __future__ import annotations

from .compression import CompressionParams

PRESETS = {
    "paper": {},  # the defaults: Δt of the tablet (5e-6 µs for the paper's), τcos = 320 µs
    "fast": {"dt_tc": 0.05},  # Δt = tc/20: 4.8 times fewer steps
}


def preset(name: str, **params) -> dict:
    """The compression parameters of preset `name`, with `params` on top (checked)."""
    if name not in PRESETS:
        raise ValueError(f"preset = {name!r} is invalid: must be one of {', '.join(PRESETS)}")
    out = {**PRESETS[name], **params}
    CompressionParams(**out)
    return out
