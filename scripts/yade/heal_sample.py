"""Shared by the YADE examples of scripts/yade/: a sample made by YADE's own packing generator
(yade.pack.SpherePack.makeCloud, in SI) inside six aabbWalls boxes, taken into healdem
(healdem.yade.from_yade), packed by wall pressure, then compressed uni-axially with local
self-healing (healdem.compression.setup/record: the paper's test at small size).
Runs inside YADE only (``yade script.py``). healdem units: mm, mg, µs; YADE: SI.
"""
import math

import numpy as np

import healdem as hd
import healdem.yade as hy
from healdem import compression
from yade import LudingMat, O, pack, utils

# The paper's Table 1 in SI (healdem.units: stiffness 1e6 N/m, density 1e3 kg/m³, viscosity 1 N s/m)
PAPER = dict(k1=2.5e6, kp=5e6, kc=1e6, ks=1e6, G0=5e-5, PhiF=0.05, frictionAngle=math.atan(1.0), density=2000.0)
TABLET = {"k2": 5.0, "radius_mean": 0.005, "p0_ratio": 1e-5, "ps": 10.0}  # σ0 = k2/a0, p0 = 1e-5 ps


def make_sample(n=125, seed=1):
    """O.bodies: about n spheres (mean radius 5e-6 m, ±15 %) by makeCloud in a cube, six walls."""
    O.reset()
    side = (n * 4 / 3 * math.pi * 5e-6**3 / 0.2) ** (1 / 3)  # a loose cloud, volume fraction about 0.2
    mid = O.materials.append(LudingMat(**PAPER))
    sp = pack.SpherePack()
    sp.makeCloud((0, 0, 0), (side, side, side), rMean=5e-6, rRelFuzz=0.15, num=n, seed=seed)
    sp.toSimulation(material=mid)
    O.bodies.append(utils.aabbWalls([(0, 0, 0), (side, side, side)], thickness=0.1 * side, material=mid))
    return len(sp)


def pack_and_compress(alpha=0.9, tau_d=0.004, k_sh=5.0, tau_cos=32.0, strain=0.03, record_every=500,
                      p_pack=10.0, pack_time=4.0):
    """healdem does the rest: pack at p_pack [1e9 Pa] (kc = 0, μ as in the material) for
    pack_time [µs], release to p0 with the x walls held, then a strain-controlled compression with local healing.
    Returns (scene, rows: list of dicts of healdem.compression.record)."""
    s = hy.from_yade(O, gamma_b=2e-4, gamma_br=5e-5)
    s.log = None
    kc = np.array(s.kc)
    s.kc[:] = 0.0                                  # sintering without adhesion, as the paper's step 2
    for w in s.walls:
        w.kc, w.mu = 0.0, 0.0
        w.set_pressure(hd.Schedule.cosine_ramp(0.0, p_pack, 0.0, 0.5))
    s.run(until=lambda: s.time >= pack_time, check_every=1000)
    s.kc[:] = kc                                   # kc = 0.2 k2 from here on
    p0 = TABLET["p0_ratio"] * TABLET["ps"]
    for w in s.walls:                              # release: x walls held, the others down to p0
        if w.axis == 0:
            w.fix()
        else:
            w.set_pressure(hd.Schedule.cosine_ramp(p_pack, p0, s.time, 0.25 * pack_time))
    s.run(until=lambda: s.time >= 1.5 * pack_time, check_every=1000)
    p = compression.CompressionParams(tau_cos=tau_cos, strain=strain, healing="local", alpha=alpha, tau_d=tau_d,
                                      k_sh=k_sh, record_every=record_every)
    ref = compression.setup(s, p, TABLET)
    rows = []

    def check():
        rows.append(compression.record(s, ref))
        return rows[-1]["strain"] >= strain

    s.run(until=check, check_every=record_every)
    return s, rows
