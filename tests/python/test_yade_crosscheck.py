"""healdem against YADE 2023.02a's Law2_ScGeom_LudingPhys_Basic (run headless by
scripts/yade/crosscheck.py --small): where the models coincide they agree to the bound of
YADE's one-step lag of k*; where they differ (the Coulomb limit) the difference is the one the
two formulas predict. doc/yade.md explains the paths and the bounds."""
import json
import os
import pathlib
import shutil
import subprocess
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
PKG = str(pathlib.Path(os.environ.get("HEALDEM_BUILD_DIR", ROOT / "build")) / "python")
RESOLUTION = 500          # --small: steps per δ* on the pair paths
K1, K2, KC, MU = 2.5, 5.0, 1.0, 0.5
LAG_BOUND = (K2 - K1) / K1 / RESOLUTION  # YADE's k* lags δmax by one step h = δ*/RESOLUTION: |Δfn| <= k1 δmax (k2-k1) h/(k* δ*)


@pytest.fixture(scope="module")
def cc(tmp_path_factory):
    if shutil.which("yade") is None:
        pytest.skip("yade is not installed (scripts/setup.sh installs it)")
    out = tmp_path_factory.mktemp("crosscheck")
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "yade" / "crosscheck.py"), "--out", str(out), "--small"],
                       capture_output=True, text=True, env={**os.environ, "PYTHONPATH": PKG}, timeout=600)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    with np.load(out / "result.npz") as z:
        return {k: z[k] for k in z.files}, json.loads((out / "summary.json").read_text())


def test_pair_paths_where_the_models_coincide(cc):
    a, summary = cc
    ds = float(a["delta_star"])
    assert ds == pytest.approx(K2 / (K2 - K1) * 0.05 * 0.005)  # δ* = k2/(k2-k1) φf a12 for two spheres of 5 µm
    for name in ("coincide", "adhesive"):
        assert summary[f"{name}_fn_max_rel"] <= LAG_BOUND, name
    # the virgin loading lines are the same to rounding: fn = k1 δ
    d = a["coincide_delta"]
    first = np.arange(len(d)) < np.argmax(d >= 0.6 * ds)
    assert a["coincide_fn_yade"][first] == pytest.approx(K1 * d[first], rel=1e-9, abs=1e-15)
    assert a["coincide_fn_healdem"][first] == pytest.approx(K1 * d[first], rel=1e-9, abs=1e-15)


def test_the_lag_of_k_star_is_the_difference_on_unloading(cc):
    # First unloading from δmax = 0.6 δ*: YADE keeps δ0 = (1 - k1/k*(δmax - h)) δmax, healdem
    # (1 - k1/k*(δmax)) δmax; so YADE - healdem = k* k1 δmax (1/k*(δmax - h) - 1/k*(δmax)).
    a, _ = cc
    ds = float(a["delta_star"])
    d = a["coincide_delta"]
    peak = int(np.argmax(d >= 0.6 * ds - 1e-15))
    h = ds / RESOLUTION
    kstar = lambda m: K1 + (K2 - K1) * m / ds  # noqa: E731
    dm = d[peak]
    expected = kstar(dm) * K1 * dm * (1 / kstar(dm - h) - 1 / kstar(dm))
    diff = a["coincide_fn_yade"][peak + 5: peak + 100] - a["coincide_fn_healdem"][peak + 5: peak + 100]
    assert diff == pytest.approx(np.full(len(diff), expected), rel=1e-3)


def test_coulomb_limit_differs_as_the_formulas_say(cc):
    a, _ = cc
    ds = float(a["delta_star"])
    d, u = a["tangential_delta"], a["tangential_u"]
    sliding = (np.abs(d - 0.6 * ds) < 1e-15) & (u > 0.9e-3)      # far past the elastic limit, δ = 0.6 δ*
    fn = K1 * 0.6 * ds                                            # virgin loading to 0.6 δ*
    assert a["tangential_ft_healdem"][sliding] == pytest.approx(MU * (fn + KC * 0.6 * ds), rel=1e-9)
    assert a["tangential_ft_yade"][sliding] == pytest.approx(MU * fn, rel=1e-9)
    adhesive = (np.abs(d - 0.12 * ds) < 1e-15) & (u > 0)         # after unloading: the adhesive branch, fn = -kc δ
    assert a["tangential_fn_healdem"][adhesive] == pytest.approx(-KC * 0.12 * ds, rel=1e-9)
    assert np.all(a["tangential_ft_healdem"][adhesive] == 0)      # healdem: μ max(0, fn + kc δ) = 0
    # YADE: μ |fn| = μ kc δ on the last unloading step, where its adhesive clamp acts exactly;
    ft_y = a["tangential_ft_yade"][adhesive]
    assert ft_y[0] == pytest.approx(MU * KC * 0.12 * ds, rel=1e-9)
    # held at constant δ its clamp is off ("only while unloading"): fn follows its lagged
    # un/reloading line, a little above -kc δ (within a few lag bounds)
    assert ft_y[1:] == pytest.approx(MU * KC * 0.12 * ds, rel=4 * LAG_BOUND)
    assert np.all(ft_y[1:] < MU * KC * 0.12 * ds)


def test_periodic_packing_under_the_same_deformation(cc):
    a, summary = cc
    fy = a["packing_force_yade"]
    assert np.abs(fy).max() > 0 and summary["packing_steps"] == len(fy)
    # strain step 4e-5 of a 0.0102 mm pitch: δ changes by about 4e-7 mm a step, 8e-4 δ*; twice that allowed
    assert summary["packing_max_rel"] <= 2 * 4e-5 * 0.0102 / 5e-4
    # tension was reached (contacts pulled apart on the way back to e = 0) and forces balance
    assert np.abs(a["packing_force_healdem"].sum(axis=1)).max() <= 1e-12 * np.abs(fy).max() * len(fy[0])
