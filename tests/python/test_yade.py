"""healdem inside YADE (`yade -n -x`, headless): bodies to and from O.bodies in SI, the live
PyRunner, names, engines in the wrong world. The YADE scripts are in tests/python/yade/."""
import json
import math
import os
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
PKG = str(pathlib.Path(os.environ.get("HEALDEM_BUILD_DIR", ROOT / "build")) / "python")
YADE = shutil.which("yade")
pytestmark = pytest.mark.skipif(YADE is None, reason="yade is not installed (scripts/setup.sh installs it)")


def run_yade(script, *args, cwd, timeout=300):
    """`yade -n -x script args` importing the healdem just built; returns the CompletedProcess."""
    env = {**os.environ, "PYTHONPATH": PKG}
    r = subprocess.run([YADE, "-n", "-x", str(script), *map(str, args)], cwd=cwd, env=env, capture_output=True,
                       text=True, timeout=timeout)
    assert r.returncode == 0, f"yade failed ({r.returncode}):\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    return r


def yade_json(name, tmp_path):
    out = tmp_path / f"{name}.json"
    run_yade(ROOT / "tests" / "python" / "yade" / f"{name}.py", out, cwd=tmp_path)
    return json.loads(out.read_text())


@pytest.fixture(scope="module")
def roundtrip(tmp_path_factory):
    return yade_json("roundtrip", tmp_path_factory.mktemp("roundtrip"))


def test_si_in_si_out(roundtrip):
    # The script's spheres: centres (1e-5 + 2.1e-5 i, 1.3e-5 + 2.1e-5 j, 1.1e-5 + 2.05e-5 k) m,
    # radii 5e-6 + 1e-7 (i + 2j + 3k) m, v = (0.1 n, -0.2, 0.05 n) m/s, w = (1e3 n, 2e3, -3e3) 1/s.
    r = roundtrip
    assert r["n"] == 18
    assert r["pos_mm"][1] == pytest.approx([1e-5 * 1e3, 1.3e-5 * 1e3, (1.1e-5 + 2.05e-5) * 1e3], rel=1e-12)
    assert r["radius_mm"][1] == pytest.approx((5e-6 + 3e-7) * 1e3, rel=1e-12)
    assert r["vel"][2] == pytest.approx([0.2 / 1e3, -0.2 / 1e3, 0.1 / 1e3], rel=1e-12)      # m/s -> mm/µs
    assert r["angvel"][1] == pytest.approx([1e3 / 1e6, 2e3 / 1e6, -3e3 / 1e6], rel=1e-12)   # 1/s -> 1/µs
    assert r["dt_us"] == pytest.approx(7e-12 / 1e-6, rel=1e-12)
    assert r["roundtrip_max_rel"] < 4e-16  # back in SI to rounding (one multiply and one divide)


def test_luding_material_and_walls_map_with_documented_factors(roundtrip):
    # LudingMat(k1=2.5e6, kp=5e6, kc=1e6, ks=1e6 N/m, G0=5e-5 N s/m, PhiF=0.05, tan(phi)=0.5, 2000 kg/m³)
    assert roundtrip["material"] == pytest.approx({"k1": 2.5, "k2": 5.0, "kc": 1.0, "kt": 1.0, "mu": 0.5,
                                                   "gamma_n": 5e-5, "gamma_t": 5e-5, "phi_f": 0.05, "density": 2.0},
                                                  rel=1e-12)
    walls = roundtrip["walls"]
    hi = {"x+": 0.065, "y+": 0.066, "z+": 0.045}
    for name, (position, mu, kc) in walls.items():
        assert position == pytest.approx(hi.get(name, 0.0), abs=1e-15)
        # YADE's Ip2: mu = tan(min(atan 0.5, atan 0.25)), kc = reduced(1e6, 3e6) = 2/(1/1e6 + 1/3e6) N/m
        assert (mu, kc) == pytest.approx((0.25, 1.5), rel=1e-12)
    assert roundtrip["engines"] == ["ForceResetter", "Collider", "InteractionLoop", "WallController", "NewtonIntegrator"]


def test_periodic_cell_and_frictmat(roundtrip):
    assert roundtrip["periodic_cell_mm"] == pytest.approx([0.04, 0.042, 0.044], rel=1e-12)
    # FrictMat(young=5e11 Pa, poisson=0.2, phi=0.3, 2500 kg/m³) on spheres of 5e-6 m: kn = E a = 2.5e6 N/m.
    assert roundtrip["frict"] == pytest.approx({"k1": 0.99 * 2.5, "k2": 2.5, "kt": 0.5, "mu": math.tan(0.3), "kc": 0.0,
                                                "density": 2.5}, rel=1e-12)


def test_to_yade_attributes_and_created_bodies(roundtrip):
    assert roundtrip["kc_attr"] == pytest.approx([1e6, 1e6], rel=1e-12)  # b.kc in N/m
    assert roundtrip["healed_attr"] == [0, 0]
    assert roundtrip["made_spheres"] == 18 and roundtrip["made_walls"] == 6
    # the wire boxes to_yade made are read back by from_yade as the same walls
    assert roundtrip["made_back_walls"] == pytest.approx({**{k: 0.0 for k in ("x-", "y-", "z-")},
                                                          "x+": 0.065, "y+": 0.066, "z+": 0.045}, rel=1e-9, abs=1e-15)


def test_refusals_name_what_is_wrong(roundtrip):
    assert "Facet" in roundtrip["refuse_tilted_facet"] and "body 1" in roundtrip["refuse_tilted_facet"]
    assert "CpmMat" in roundtrip["refuse_material"]
    assert "non-dynamic" in roundtrip["refuse_fixed"] and "body 0" in roundtrip["refuse_fixed"]
    assert "missing x-" in roundtrip["refuse_partial_walls"]


def test_names_and_engines_belong_to_their_world(roundtrip):
    assert roundtrip["star_import_overlap"] == [] and roundtrip["yade_names_intact"]
    assert "healdem.NewtonIntegrator" in roundtrip["o_engines_error"] and "scene.engines" in roundtrip["o_engines_error"]
    assert "YADE engine" in roundtrip["scene_engines_error"] and "O.engines" in roundtrip["scene_engines_error"]


def test_live_pyrunner_advances_mirrors_and_pauses(tmp_path):
    r = yade_json("live", tmp_path)
    assert r["engines"] == ["PyRunner"] and r["steps_after_attach"] == 0
    assert (r["iter_after_3"], r["steps_after_3"]) == (3, 150)          # 50 healdem steps per YADE iteration
    assert r["yade_pos0_m"] == pytest.approx([x * 1e-3 for x in r["healdem_pos0_mm"]], rel=1e-14)
    assert r["yade_time_s"] == pytest.approx(r["healdem_time_us"] * 1e-6, rel=1e-12)
    assert r["steps_at_pause"] == 400 and r["plot_rows"] == 8           # paused by until(), one plot row per iteration
    assert r["colors"] == [pytest.approx([0.55, 0.65, 0.85]), pytest.approx(r["healed_color"])]
    assert r["engines_after_detach"] == 0


WALLS_SCRIPT = r"""
# `yade -n -x walls.py OUT.json`: spheres overlapping walls on either side (from_yade's check
# against what healdem accepts), the walls' kc and mu against YADE's own Ip2 on a real
# interaction, YADE's sphere-wall law, and a packing compacted by YADE itself imported.
import json, math, sys
import numpy as np
import healdem as hd, healdem.yade as hy
from yade import *
from yade import pack, utils

A, L = 5e-6, 4e-5
DSTAR = 5e6 / (5e6 - 2.5e6) * 0.05 * 2 * A     # healdem's virgin sphere-wall limit: k2/(k2-k1) phi_f 2a
out = {"dstar": DSTAR}

def mat(kc, phi, k1=2.5e6, kp=5e6):
    return O.materials.append(LudingMat(k1=k1, kp=kp, kc=kc, ks=1e6, G0=0, PhiF=0.05, frictionAngle=phi,
                                        density=2000))

def boxed(d_lo, d_hi, kcs=1e6, kcw=3e6, phis=math.atan(0.5), phiw=math.atan(0.25), two=False):
    # sphere 0 overlaps wall x- by d_lo, sphere 1 wall x+ by d_hi, sphere 2 touches nothing
    O.reset()
    ms, mw = mat(kcs, phis), mat(kcw, phiw)
    m2 = mat(2 * kcs + 1e5, phis) if two else ms
    O.bodies.append([utils.sphere((A - d_lo, L / 4, L / 2), A, material=ms),
                     utils.sphere((L - A + d_hi, 3 * L / 4, L / 2), A, material=ms),
                     utils.sphere((L / 2, L / 2, L / 2), A, material=m2)])
    for axis in range(3):
        O.bodies.append(utils.wall(0.0, axis=axis, sense=1, material=mw))
        O.bodies.append(utils.wall(L, axis=axis, sense=-1, material=mw))

def attempt(**kw):
    try:
        s = hy.from_yade(O, **kw)
        s.log = None
        s.run(1)
        return {"ok": True, "load": {w.name: w.load for w in s.walls},
                "adopt": [e.adopt_overlaps for e in s.engines if type(e).__name__ == "InteractionLoop"][0]}
    except (ValueError, TypeError, RuntimeError) as e:
        return {"ok": False, "error": str(e)}

boxed(0.5 * DSTAR, 0.5 * DSTAR); out["half_dstar_both_sides"] = attempt()
boxed(1e-3 * DSTAR, 0.0); out["touching_low"] = attempt()
boxed(0.0, 1e-3 * DSTAR); out["touching_high"] = attempt()
boxed(0.0, 1.5 * DSTAR); out["deep_high"] = attempt()
boxed(1.5 * DSTAR, 0.0); out["deep_low"] = attempt()
boxed(0.0, 1.5 * DSTAR); out["deep_high_adopted"] = attempt(adopt_overlaps=True)
boxed(0.0, 1.2 * A); out["centre_beyond_adopted"] = attempt(adopt_overlaps=True)
boxed(0.0, 0.0, two=True); out["two_kc"] = attempt()

# kc and mu: from_yade's wall against the phys YADE's own Ip2 makes for a sphere on a wall, and
# YADE's sphere-wall law along a loading and unloading path.
out["ip2"] = {}
for label, kcs, kcw in (("both", 1e6, 3e6), ("sphere_kc_0", 0.0, 3e6), ("wall_kc_0", 1e6, 0.0)):
    boxed(0.0, 0.0, kcs=kcs, kcw=kcw)
    s = hy.from_yade(O)
    mine = {w.name: (w.mu, w.kc) for w in s.walls}
    b = O.bodies[0]
    b.state.blockedDOFs = "xyzXYZ"
    O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Wall_Aabb()]),
                 InteractionLoop([Ig2_Wall_Sphere_ScGeom(), Ig2_Sphere_Sphere_ScGeom()],
                                 [Ip2_LudingMat_LudingMat_LudingPhys()], [Law2_ScGeom_LudingPhys_Basic()]),
                 NewtonIntegrator(damping=0)]
    O.dt = 1e-12
    path = [0.5 * DSTAR * k / 50 for k in range(51)] + [0.5 * DSTAR * (1 - k / 50) for k in range(1, 26)]
    forces = []
    for d in path:
        b.state.pos = Vector3(A - d, L / 4, L / 2)
        O.step()
        forces.append(O.forces.f(b.id)[0])
    phys = [i.phys for i in O.interactions if i.isReal and b.id in (i.id1, i.id2)][0]
    out["ip2"][label] = {"healdem_kc_N_per_m": mine["x-"][1] * 1e6, "healdem_mu": mine["x-"][0],
                         "yade_kc": phys.kc, "yade_tan": phys.tangensOfFrictionAngle, "yade_kp": phys.kp,
                         "yade_DeltPMax": phys.DeltPMax, "path": path, "force": forces}

# A packing compacted in YADE (its walls pushed in until they carry 2 N), then imported.
O.reset()
mid = mat(1e6, math.atan(0.5))
side = (27 * 4 / 3 * math.pi * A**3 / 0.3) ** (1 / 3)
sp = pack.SpherePack()
sp.makeCloud((0, 0, 0), (side, side, side), rMean=A, rRelFuzz=0.15, num=27, seed=1)
sp.toSimulation(material=mid)
walls = O.bodies.append(utils.aabbWalls([(0, 0, 0), (side, side, side)], thickness=0.1 * side, material=mid))
O.engines = [ForceResetter(), InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()]),
             InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Box_Sphere_ScGeom()], [Ip2_LudingMat_LudingMat_LudingPhys()],
                             [Law2_ScGeom_LudingPhys_Basic()]),
             NewtonIntegrator(damping=0.5)]
O.dt = 4e-11
c = Vector3(side / 2, side / 2, side / 2)
for w in walls:
    d = c - O.bodies[w].state.pos
    axis = max(range(3), key=lambda k: abs(d[k]))
    v = Vector3(0, 0, 0)
    v[axis] = math.copysign(5.0, d[axis])
    O.bodies[w].state.vel = v
it = 0
while max(O.forces.f(w).norm() for w in walls) < 2.0 and it < 100000:
    O.run(200, True)
    it += 200
for w in walls:
    O.bodies[w].state.vel = Vector3(0, 0, 0)
O.run(5000, True)
sph = hy.spheres_of(O)
pos = np.array([tuple(b.state.pos) for b in sph])
r = np.array([b.shape.radius for b in sph])
box = {}
for w in walls:
    b = O.bodies[w]
    axis = int(np.argmin(np.asarray(b.shape.extents)))
    inner = 1 if c[axis] > b.state.pos[axis] else -1
    box[(axis, inner)] = b.state.pos[axis] + inner * b.shape.extents[axis]
lo = np.array([box[(k, 1)] for k in range(3)])
hi = np.array([box[(k, -1)] for k in range(3)])
out["compacted"] = {"iterations": it, "n": len(sph),
                    "overlap_low_max": float(np.max(r[:, None] - (pos - lo))),
                    "overlap_high_max": float(np.max(r[:, None] - (hi - pos))),
                    "dstar_min": float(0.2 * r.min())}
out["compacted"].update(attempt())
with open(sys.argv[1], "w") as f:
    json.dump(out, f)
"""


@pytest.fixture(scope="module")
def walls(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("walls")
    (tmp / "walls.py").write_text(WALLS_SCRIPT)
    run_yade(tmp / "walls.py", tmp / "walls.json", cwd=tmp)
    return json.loads((tmp / "walls.json").read_text())


def test_from_yade_accepts_wall_overlaps_below_delta_star_on_either_side(walls):
    # healdem accepts a virgin sphere-wall overlap up to delta* = k2/(k2-k1) phi_f 2a = 1e-6 m here
    ok = walls["half_dstar_both_sides"]
    assert ok["ok"], ok
    loads = ok["load"]
    assert loads["x-"] > 0 and loads["x+"] == pytest.approx(loads["x-"], rel=1e-9)  # the same overlap on both sides
    assert loads["x-"] == pytest.approx(2.5 * 0.5 * walls["dstar"] * 1e3, rel=1e-6)  # k1 delta [mg/µs² x mm]
    assert walls["touching_low"]["ok"] and walls["touching_high"]["ok"], walls
    for case, name in (("deep_high", "x+"), ("deep_low", "x-")):
        e = walls[case]
        assert not e["ok"] and f"overlaps wall {name} by 1.5e-06 m > delta* = 1e-06 m" in e["error"], e
        assert "adopt_overlaps=True" in e["error"]
    adopted = walls["deep_high_adopted"]
    assert adopted["ok"] and adopted["adopt"] and adopted["load"]["x+"] > 0, adopted
    beyond = walls["centre_beyond_adopted"]
    assert not beyond["ok"] and "centre on or beyond wall x+" in beyond["error"], beyond


def test_a_packing_compacted_in_yade_is_imported(walls):
    c = walls["compacted"]
    assert c["n"] >= 20 and c["iterations"] > 0
    assert c["overlap_high_max"] > 0 and c["overlap_low_max"] > 0   # YADE's walls hold it on both sides
    assert max(c["overlap_high_max"], c["overlap_low_max"]) < c["dstar_min"]
    assert c["ok"], c
    assert all(v > 0 for v in c["load"].values())                   # healdem's walls take the load over


def test_wall_kc_and_mu_are_what_yade_ip2_gives_the_wall_contact(walls):
    for label, expected in (("both", 2 / (1 / 1e6 + 1 / 3e6)), ("sphere_kc_0", 6e6), ("wall_kc_0", 2e6)):
        r = walls["ip2"][label]
        # YADE's Ip2 mixes the wall material's kc by its reduced() (a zero term dropped: 2x the other)
        assert r["yade_kc"] == pytest.approx(expected, rel=1e-12)
        assert r["healdem_kc_N_per_m"] == pytest.approx(r["yade_kc"], rel=1e-12)
        assert r["healdem_mu"] == pytest.approx(r["yade_tan"], rel=1e-12) and r["yade_tan"] == pytest.approx(0.25)
        # ... but never uses it: delta* = 0 for a wall (no radius), so YADE's law is a linear spring kp
        # on loading and unloading alike, without plasticity or adhesion
        assert r["yade_DeltPMax"] == 0.0
        # (path[0] = 0: no contact yet; at the contact's first step YADE's k2 = DeltMax/DeltPMax = 0/0 is NaN and
        # the force 0)
        d, f = np.array(r["path"])[2:], np.array(r["force"])[2:]
        assert r["force"][:2] == [0.0, 0.0]
        assert r["path"][50] > r["path"][-1] > 0 and d.size == 74             # loaded to 0.5 delta*, unloaded to half
        np.testing.assert_allclose(f / d, r["yade_kp"], rtol=1e-9)
    e = walls["two_kc"]
    assert not e["ok"] and "a healdem wall has one mu and kc for every particle" in e["error"], e
