"""healdem: a DEM engine for particulate self-healing materials (Herbst & Luding 2008).

Units throughout: length mm, mass mg, time µs (force 1e3 N, stiffness 1e6 N/m, stress 1e9 Pa).
"""
from ._healdem import Branch, HealMat, HealPhys, Wall, harmonic_mean
from .lawtester import LawTester

__version__ = "0.1.0"
__all__ = ["Branch", "HealMat", "HealPhys", "LawTester", "Wall", "harmonic_mean", "__version__"]
