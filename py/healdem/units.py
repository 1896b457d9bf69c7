"""Unit conversion between healdem (length mm, mass mg, time µs) and SI (YADE).

Multiply a healdem value by the factor to get SI; divide an SI value by it to get healdem's.

    =================  ==================  ========  ======================
    quantity           healdem unit        factor    SI unit
    =================  ==================  ========  ======================
    length             mm                  1e-3      m
    mass               mg                  1e-6      kg
    time               µs                  1e-6      s
    velocity           mm/µs               1e3       m/s
    angular velocity   1/µs                1e6       1/s
    acceleration       mm/µs²              1e9       m/s²
    density            mg/mm³              1e3       kg/m³
    force              mg mm/µs²           1e3       N
    torque, energy     mg mm²/µs²          1         N m = J
    stiffness          mg/µs²              1e6       N/m
    viscosity          mg/µs               1         N s/m (= kg/s)
    stress, pressure   mg/(mm µs²)         1e9       Pa
    =================  ==================  ========  ======================

``to_si(value, "stiffness")`` and ``from_si(value, "stiffness")`` take the quantity's name.
"""
from __future__ import annotations

# Literal powers of ten, not products of the base factors: LENGTH / TIME is 1000.0000000000001 in
# floating point, which would turn a YADE stiffness of 2.5e6 N/m into 2.4999999999999996 mg/µs².
LENGTH = 1e-3
MASS = 1e-6
TIME = 1e-6
VELOCITY = 1e3
ANGULAR_VELOCITY = 1e6
ACCELERATION = 1e9
DENSITY = 1e3
FORCE = 1e3
TORQUE = 1.0
ENERGY = 1.0
STIFFNESS = 1e6
VISCOSITY = 1.0
STRESS = 1e9

FACTORS = {"length": LENGTH, "mass": MASS, "time": TIME, "velocity": VELOCITY,
           "angular_velocity": ANGULAR_VELOCITY, "acceleration": ACCELERATION, "density": DENSITY,
           "force": FORCE, "torque": TORQUE, "energy": ENERGY, "stiffness": STIFFNESS,
           "viscosity": VISCOSITY, "stress": STRESS}

__all__ = ["FACTORS", "to_si", "from_si"] + [k.upper() for k in FACTORS]


def _factor(quantity: str) -> float:
    try:
        return FACTORS[quantity]
    except KeyError:
        raise ValueError(f"quantity = {quantity!r} is invalid: must be one of {', '.join(FACTORS)}") from None


def to_si(value, quantity: str):
    """healdem units -> SI (numbers or numpy arrays)."""
    return value * _factor(quantity)


def from_si(value, quantity: str):
    """SI -> healdem units (numbers or numpy arrays)."""
    return value / _factor(quantity)
