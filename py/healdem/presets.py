"""Named numerical settings of a compression and of a tablet's preparation, chosen from the
accuracy-cost study (doc/accuracy-cost.md).

Compressions (`preset`, `PRESETS`). They change the time step only, never the experiment (τcos,
the strain, the tablet). `paper`: Herbst & Luding's own. `fast`: Δt = tc/20, 4.8 times fewer
steps; σmax/σ0 within 0.6 % (no healing) and 2.3 % (fast healing) of the paper's settings, well
inside the scatter between tablets. `explore`: Δt = 0.3 tc, about 30 times fewer steps; σmax/σ0 within
2 % (no healing) and 10 % (fast healing, about the noise of a single run): for scanning a
parameter space, whose chosen points are then rerun with `fast`. A preset gives defaults: any
parameter given beside it wins.

    compress("tablet/", "run/", **preset("fast", healing="local"))
    python3 -m healdem compress --tablet DIR --out RUN --preset fast --healing local
    python3 -m healdem sweep ... --preset fast

Preparations (`tablet_preset`, `TABLET_PRESETS`). `paper`: the paper's fixed relaxation,
187.5 + 50 + 50 µs. `quiet`: each relaxation step ends once the kinetic energy per particle is
below 1e-22 (relax_quiet): the paper-size tablet prepares in 11.7 times fewer steps; its ν is
0.57 % lower than the paper protocol's (systematic, nine times the scatter between tablets: the
long relaxation's slow compaction, which no threshold from 1e-20 to 1e-24 keeps), its σmax/σ0
within 1.2 % (no healing) and 3.2 % (fast healing) of the paper protocol's tablet, inside the
scatter.

    prepare("tablet/", **tablet_preset("quiet", n=1728, seed=2))
    python3 -m healdem prepare --out DIR --preset quiet --seed 2
    python3 -m healdem sweep ... --prepare relax_quiet=1e-22
"""
from __future__ import annotations

from .compression import CompressionParams
from .tablet import TabletParams

PRESETS = {
    "paper": {},  # the defaults: Δt of the tablet (5e-6 µs for the paper's), τcos = 320 µs
    "fast": {"dt_tc": 0.05},
    "explore": {"dt_tc": 0.3},  # half the one-contact stability bound (0.62 tc); the paper-size tablet's own is 0.51 tc
}


def below(values: dict, given) -> dict:
    """A preset's `values` as defaults under the parameters named in `given`: a time step given as
    dt replaces the preset's dt_tc (the two are exclusive), as any option given beside a preset wins."""
    return {k: v for k, v in values.items() if k not in given and not (k == "dt_tc" and "dt" in given)}


def _named(presets: dict, check, name: str, params: dict) -> dict:
    """Preset `name` of `presets` with `params` on top, checked by constructing `check` from it."""
    if name not in presets:
        raise ValueError(f"preset = {name!r} is invalid: must be one of {', '.join(presets)}")
    out = {**below(presets[name], {k for k, v in params.items() if k != "dt" or v}), **params}
    check(**out)
    return out


def preset(name: str, **params) -> dict:
    """The compression parameters of preset `name`, with `params` on top (checked)."""
    return _named(PRESETS, CompressionParams, name, params)


TABLET_PRESETS = {
    "paper": {},  # the defaults: the paper's protocol
    "quiet": {"relax_quiet": 1e-22},
}


def tablet_preset(name: str, **params) -> dict:
    """The preparation parameters of preset `name`, with `params` on top (checked)."""
    return _named(TABLET_PRESETS, TabletParams, name, params)
