# The YADE half of scripts/yade/crosscheck.py (run there as `yade -n -x crosscheck_yade.py IN.json OUT.npz`).
# Everything here is SI. Bodies are driven kinematically: every step the positions (and the
# angular velocity of sphere 0 of a pair) are set, all DOFs blocked, velocities 0, then O.step();
# YADE's Law2_ScGeom_LudingPhys_Basic computes the forces of that configuration.
import json
import math
import sys

import numpy as np
from yade import (Bo1_Sphere_Aabb, ForceResetter, Ig2_Sphere_Sphere_ScGeom, InsertionSortCollider, InteractionLoop,
                  Ip2_LudingMat_LudingMat_LudingPhys, Law2_ScGeom_LudingPhys_Basic, LudingMat, Matrix3,
                  NewtonIntegrator, O, Vector3, utils)


def luding(m):
    return LudingMat(k1=m["k1"], kp=m["kp"], kc=m["kc"], ks=m["ks"], G0=0.0, PhiF=m["PhiF"],
                     frictionAngle=math.atan(m["mu"]), density=m["density"])


def engines(verlet):
    return [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb()], verletDist=verlet),
            InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [Ip2_LudingMat_LudingMat_LudingPhys()],
                            [Law2_ScGeom_LudingPhys_Basic()]),
            NewtonIntegrator(damping=0, gravity=(0, 0, 0))]


def pair(p):
    """Sphere 0 at the origin, sphere 1 on +z at overlap delta[k]; sphere 0 spins about x with
    omega[k] (a tangential surface displacement along -y). Returns fn and |ft| per step [N]."""
    O.reset()
    mid = O.materials.append(luding(p["mat"]))
    r0, r1 = p["radius"]
    O.bodies.append([utils.sphere((0, 0, 0), r0, material=mid), utils.sphere((0, 0, r0 + r1), r1, material=mid)])
    for b in O.bodies:
        b.state.blockedDOFs = "xyzXYZ"
    O.engines = engines(0.5 * min(r0, r1))
    O.dt = p["dt"]
    fn, ft = [], []
    for d, w in zip(p["delta"], p["omega"]):
        O.bodies[1].state.pos = Vector3(0, 0, r0 + r1 - d)
        O.bodies[0].state.angVel = Vector3(w, 0, 0)
        O.step()
        i = O.interactions[0, 1] if O.interactions.has(0, 1) else None
        if i is None or not i.isReal:
            fn.append(0.0)
            ft.append(0.0)
        else:
            fn.append(i.phys.normalForce.dot(i.geom.normal))
            ft.append(i.phys.shearForce.norm())
    return np.array(fn), np.array(ft)


def packing(p):
    """Periodic cell diag(stretch[k]) * L with the particles at diag(stretch[k]) X; returns the
    force on every particle at every step (steps, N, 3) [N]."""
    O.reset()
    O.periodic = True
    X, r, L = np.array(p["X"]), np.array(p["radius"]), np.array(p["L"])
    O.cell.hSize = Matrix3(L[0], 0, 0, 0, L[1], 0, 0, 0, L[2])
    mid = O.materials.append(luding(p["mat"]))
    O.bodies.append([utils.sphere(tuple(x), float(a), material=mid) for x, a in zip(X, r)])
    for b in O.bodies:
        b.state.blockedDOFs = "xyzXYZ"
    O.engines = engines(0.5 * r.min())
    O.dt = p["dt"]
    out = np.empty((len(p["stretch"]), len(r), 3))
    for k, s in enumerate(np.array(p["stretch"])):
        O.cell.hSize = Matrix3(s[0] * L[0], 0, 0, 0, s[1] * L[1], 0, 0, 0, s[2] * L[2])
        for b, x in zip(O.bodies, X):
            b.state.pos = Vector3(*(s * x))
        O.step()
        out[k] = [tuple(O.forces.f(b.id)) for b in O.bodies]
    return out


spec = json.load(open(sys.argv[1]))
result = {}
for name, p in spec["pairs"].items():
    result[f"{name}_fn"], result[f"{name}_ft"] = pair(p)
if "packing" in spec:
    result["packing_force"] = packing(spec["packing"])
np.savez(sys.argv[2], **result)
print("CROSSCHECK_YADE_DONE", sorted(result))
