"""healdem inside YADE (`yade -n -x`, headless): bodies to and from O.bodies in SI, the live
PyRunner, names, engines in the wrong world. The YADE scripts are in tests/python/yade/."""
import json
import math
import os
import pathlib
import shutil
import subprocess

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
        assert (mu, kc) == pytest.approx((0.25, 3.0), rel=1e-12)  # the walls' LudingMat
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
