# Run by test_yade.py: `yade -n -x roundtrip.py OUT.json`. A YADE scene in SI (LudingMat spheres
# inside six utils.wall walls, and a periodic one) goes to healdem and back; what came back, what
# healdem holds and YADE's messages are written to OUT.json for the test to judge.
import json
import math
import sys

import healdem as hd
import healdem.yade as hy
from healdem import *  # noqa: F401,F403  (must hide none of YADE's names: checked below)
from yade import LudingMat, FrictMat, O, utils, Vector3, Matrix3, ForceResetter as YadeForceResetter
import yade
import yade.wrapper

out = {}
mat = LudingMat(k1=2.5e6, kp=5e6, kc=1e6, ks=1e6, G0=5e-5, PhiF=0.05, frictionAngle=math.atan(0.5), density=2000.0)
wall_mat = LudingMat(k1=2.5e6, kp=5e6, kc=3e6, ks=1e6, G0=0, PhiF=0.05, frictionAngle=math.atan(0.25), density=2000.0)
mid = O.materials.append(mat)
wid = O.materials.append(wall_mat)
spheres = [((1e-5 + 2.1e-5 * i, 1.3e-5 + 2.1e-5 * j, 1.1e-5 + 2.05e-5 * k), 5e-6 + 1e-7 * (i + 2 * j + 3 * k))
           for i in range(3) for j in range(3) for k in range(2)]
ids = O.bodies.append([utils.sphere(c, r, material=mid) for c, r in spheres])
for n, i in enumerate(ids):
    O.bodies[i].state.vel = Vector3(0.1 * n, -0.2, 0.05 * n)
    O.bodies[i].state.angVel = Vector3(1e3 * n, 2e3, -3e3)
for axis in range(3):
    O.bodies.append(utils.wall(0.0, axis=axis, sense=1, material=wid))
    O.bodies.append(utils.wall((6.5e-5, 6.6e-5, 4.5e-5)[axis], axis=axis, sense=-1, material=wid))
O.dt = 7e-12

out["star_import_overlap"] = sorted(set(hd.__all__) & (set(dir(yade.wrapper)) | set(dir(yade))))
out["yade_names_intact"] = ForceResetter is YadeForceResetter  # noqa: F405
s = hy.from_yade(O, use_yade_dt=True)
out["n"] = s.n
out["pos_mm"] = s.pos.tolist()
out["radius_mm"] = s.radius.tolist()
out["vel"] = s.vel.tolist()
out["angvel"] = s.angvel.tolist()
out["dt_us"] = s.dt
out["material"] = {f: getattr(s.materials[0], f) for f in ("k1", "k2", "kc", "kt", "mu", "gamma_n", "gamma_t", "phi_f",
                                                           "density")}
out["walls"] = {w.name: [w.position, w.mu, w.kc] for w in s.walls}
out["engines"] = [type(e).__name__ for e in s.engines]

# SI in, SI out: to_yade into the same bodies, nothing advanced.
before = {i: [*O.bodies[i].state.pos, O.bodies[i].shape.radius, *O.bodies[i].state.vel, *O.bodies[i].state.angVel]
          for i in ids}
hy.to_yade(s, O)
def state(i):
    b = O.bodies[i]
    return [*b.state.pos, b.shape.radius, *b.state.vel, *b.state.angVel]


out["roundtrip_max_rel"] = max(abs(x - y) / max(abs(y), 1e-300) for i in ids for x, y in zip(state(i), before[i]))
out["kc_attr"] = [O.bodies[i].kc for i in ids[:2]]
out["healed_attr"] = [O.bodies[i].healed for i in ids[:2]]
out["color"] = list(O.bodies[ids[0]].shape.color)

# Refusals name the body.
def refused(make):
    O.reset()
    try:
        make()
        hy.from_yade(O)
    except (TypeError, ValueError) as e:
        return str(e)
    return None

out["refuse_tilted_facet"] = refused(lambda: O.bodies.append(
    [utils.sphere((0, 0, 0), 1e-5), utils.facet([(0, 0, 0), (1e-4, 0, 1e-5), (0, 1e-4, 0)])]))
out["refuse_material"] = refused(lambda: O.bodies.append(utils.sphere((0, 0, 0), 1e-5, material=O.materials.append(
    yade.wrapper.CpmMat()))))
out["refuse_fixed"] = refused(lambda: O.bodies.append(utils.sphere((0, 0, 0), 1e-5, fixed=True)))
out["refuse_partial_walls"] = refused(lambda: O.bodies.append(
    [utils.sphere((5e-5, 5e-5, 5e-5), 1e-5), utils.wall(0, axis=2, sense=1)]))

# Engines in the wrong world.
try:
    O.engines = [YadeForceResetter(), hd.NewtonIntegrator()]
    out["o_engines_error"] = None
except TypeError as e:
    out["o_engines_error"] = str(e)
try:
    s.engines = [YadeForceResetter()]
    out["scene_engines_error"] = None
except TypeError as e:
    out["scene_engines_error"] = str(e)

# A periodic cell and a FrictMat; to_yade into an empty O.bodies creates spheres and walls.
O.reset()
O.periodic = True
O.cell.hSize = Matrix3(4e-5, 0, 0, 0, 4.2e-5, 0, 0, 0, 4.4e-5)
fm = O.materials.append(FrictMat(young=5e11, poisson=0.2, frictionAngle=0.3, density=2500))
O.bodies.append([utils.sphere((1e-5 * (1 + i), 2e-5, 2e-5), 5e-6, material=fm) for i in range(3)])
p = hy.from_yade(O)
out["periodic_cell_mm"] = list(p.cell_size)
out["frict"] = {f: getattr(p.materials[0], f) for f in ("k1", "k2", "kt", "mu", "kc", "density")}
O.reset()
made = hy.to_yade(s, O)
out["made_spheres"] = len(made)
out["made_walls"] = sum(1 for b in O.bodies if type(b.shape).__name__ == "Box")
back = hy.from_yade(O)
out["made_back_walls"] = {w.name: w.position for w in back.walls}
with open(sys.argv[1], "w") as f:
    json.dump(out, f)
