"""healdem: a DEM engine for particulate self-healing materials (Herbst & Luding 2008).

Units throughout: length mm, mass mg, time µs (force 1e3 N, stiffness 1e6 N/m, stress 1e9 Pa).
"""
import os as _os

# OpenMP's barriers spin up to 300000 rounds before they sleep (libgomp's default), which burns a
# core that another process may need (a sweep of many runs, a shared machine); healdem's own
# waits spin about 20-50 µs, then sleep. libgomp reads this when it is loaded with the module
# below (not if the process loaded it before, as YADE does); a value set by the user stands.
_os.environ.setdefault("GOMP_SPINCOUNT", "20000")

from . import scene as _scene  # noqa: F401,E402  (attaches Scene.run, Scene.engines and Recorder.frame)
from ._healdem import (  # noqa: E402
    STATE_FORMAT_VERSION,
    BackgroundDamping,
    Branch,
    Collider,
    Engine,
    ForceResetter,
    HealMat,
    HealPhys,
    Ig2_Sphere_Sphere_ScGeom,
    Ig2_Wall_Sphere_ScGeom,
    InteractionLoop,
    Ip2_HealMat_HealMat_HealPhys,
    Law2_ScGeom_HealPhys_Luding,
    NewtonIntegrator,
    Recorder,
    Scene,
    Schedule,
    UnstableRunError,
    Wall,
    WallController,
    WallMode,
    harmonic_mean,
)
from .lawtester import LawTester  # noqa: E402

__version__ = "0.1.0"
__all__ = [
    "BackgroundDamping", "Branch", "Collider", "Engine", "ForceResetter", "HealMat", "HealPhys",
    "Ig2_Sphere_Sphere_ScGeom", "Ig2_Wall_Sphere_ScGeom", "InteractionLoop", "Ip2_HealMat_HealMat_HealPhys",
    "Law2_ScGeom_HealPhys_Luding", "LawTester", "NewtonIntegrator", "Recorder", "STATE_FORMAT_VERSION", "Scene",
    "Schedule", "UnstableRunError", "Wall", "WallController", "WallMode", "harmonic_mean", "__version__",
]
