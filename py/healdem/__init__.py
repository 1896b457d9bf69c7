"""healdem: a DEM engine for particulate self-healing materials (Herbst & Luding 2008).

Units throughout: length mm, mass mg, time µs (force 1e3 N, stiffness 1e6 N/m, stress 1e9 Pa).
"""
from . import scene as _scene  # noqa: F401  (attaches Scene.run, Scene.engines and Recorder.frame)
from ._healdem import (
    STATE_FORMAT_VERSION,
    BackgroundDamping,
    Branch,
    Collider,
    Engine,
    ForceResetter,
    HealMat,
    HealingEngine,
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
    ScheduleKind,
    UnstableRunError,
    Wall,
    WallController,
    WallMode,
    harmonic_mean,
)
from .lawtester import LawTester
from . import compression, measure, parameters, results, tablet  # noqa: F401
from .results import load_results

__version__ = "0.1.0"
__all__ = [
    "BackgroundDamping", "Branch", "Collider", "Engine", "ForceResetter", "HealMat", "HealPhys", "HealingEngine",
    "Ig2_Sphere_Sphere_ScGeom", "Ig2_Wall_Sphere_ScGeom", "InteractionLoop", "Ip2_HealMat_HealMat_HealPhys",
    "Law2_ScGeom_HealPhys_Luding", "LawTester", "NewtonIntegrator", "Recorder", "STATE_FORMAT_VERSION", "Scene",
    "Schedule", "ScheduleKind", "UnstableRunError", "Wall", "WallController", "WallMode", "harmonic_mean", "load_results", "__version__",
]
