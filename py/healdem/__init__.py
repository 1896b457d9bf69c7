"""healdem: a DEM engine for particulate self-healing materials (Herbst & Luding 2008).

Units throughout: length mm, mass mg, time µs (force 1e3 N, stiffness 1e6 N/m, stress 1e9 Pa).
"""
import sys

from . import scene as _scene  # noqa: F401  (attaches Scene.run, Scene.engines and Recorder.frame)
from ._healdem import (
    STATE_FORMAT_VERSION,
    BackgroundDamping,
    Branch,
    Collider,
    EnergyTracker,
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
from . import compression, measure, parameters, presets, results, sweep, tablet, units, vtk  # noqa: F401
from .results import load_results
from .sweep import load_sweep

__version__ = "0.1.0"
# YADE defines Collider, EnergyTracker, Engine, ForceResetter, Ig2_Sphere_Sphere_ScGeom, Ig2_Wall_Sphere_ScGeom,
# InteractionLoop, LawTester, NewtonIntegrator, Recorder, Scene and Wall too: those stay out of
# __all__ so that `from healdem import *` in a YADE script hides none of YADE's classes (write
# `import healdem as hd` and hd.Scene(), hd.ForceResetter(), ...; tests/python/test_yade.py checks it).
YADE_NAMES = ("Collider", "EnergyTracker", "Engine", "ForceResetter", "Ig2_Sphere_Sphere_ScGeom", "Ig2_Wall_Sphere_ScGeom",
              "InteractionLoop", "LawTester", "NewtonIntegrator", "Recorder", "Scene", "Wall")
__all__ = [
    "BackgroundDamping", "Branch", "HealMat", "HealPhys", "HealingEngine", "Ip2_HealMat_HealMat_HealPhys",
    "Law2_ScGeom_HealPhys_Luding", "STATE_FORMAT_VERSION", "Schedule", "ScheduleKind", "UnstableRunError",
    "WallController", "WallMode", "harmonic_mean", "load_results", "__version__",
]

if "yade.wrapper" in sys.modules:  # imported inside YADE: healdem engines in O.engines get a clear message
    from .yade import guard_yade_engines

    guard_yade_engines()
