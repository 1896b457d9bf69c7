"""The accuracy-cost study (scripts/studies/accuracy_cost.py) at toy size: every part runs through
the sweep machinery, the report tables every run against the reference and draws the plot."""
import json
import pathlib
import shutil
import sys

import pandas as pd

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_the_accuracy_cost_study_runs_every_part_and_reports_them(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(ROOT / "scripts" / "studies"))
    import accuracy_cost

    out = tmp_path / "out"
    assert accuracy_cost.main(["--smoke", "--work", str(tmp_path / "work"), "--out", str(out)]) == 0
    table = pd.read_csv(out / "accuracy_cost.csv")
    assert set(table["part"]) == set(accuracy_cost.PARTS) - {"n_speed"}  # a measurement, not runs
    speeds = json.loads((tmp_path / "work" / "n" / accuracy_cost.N_SPEED).read_text())["ms_per_step"]
    assert set(speeds) == {"reference", "27", "64"} and all(v > 0 for v in speeds.values())
    assert set(table["case"]) == {"none", "fast"}
    ref = table[table["part"] == "ref"]
    assert len(ref) == 2 and (ref["error"] == 0).all() and (ref["speedup"] == 1).all()
    # A larger Δt takes fewer steps; a faster compression too.
    dt = table[table["part"] == "dt"]
    assert (dt["steps"] < ref["steps"].max()).all()
    assert (table[table["part"] == "tau_cos"]["steps"] < ref["steps"].max()).all()
    # The relaxation's economy: its tablet ended its relaxation early (quiet).
    stages = pd.read_csv(next((tmp_path / "work" / "relax" / "tablets").glob("*")) / "stages.csv")
    assert "quiet" in set(stages["ended_by"].iloc[3:])
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["scatter"]) == set(summary["noise_floor"]) == {"none", "fast"}
    assert (out / "pareto.png").stat().st_size > 10_000
    # A fresh work folder (another machine, a lost one) loses no run that landed in OUT: reporting
    # it gives the same table, and part n for one N adds that N's runs to the landed ones.
    key = ["part", "case", "label"]
    landed = table.sort_values(key, ignore_index=True)
    assert accuracy_cost.main(["--smoke", "--report-only", "--work", str(tmp_path / "fresh"), "--out", str(out)]) == 0
    pd.testing.assert_frame_equal(pd.read_csv(out / "accuracy_cost.csv").sort_values(key, ignore_index=True), landed)
    shutil.rmtree(tmp_path / "work" / "n")
    assert accuracy_cost.main(["--smoke", "--parts", "n", "--n", "64", "--work", str(tmp_path / "work"),
                               "--out", str(out)]) == 0
    again = pd.read_csv(out / "accuracy_cost.csv").sort_values(key, ignore_index=True)
    clocks = ["wall_clock_s", "prep_wall_clock_s"]  # all but the wall clocks: deterministic
    pd.testing.assert_frame_equal(again.drop(columns=clocks), landed.drop(columns=clocks))
    assert set(pd.read_csv(out / "sweeps" / "n.csv")["n"]) == {27, 64}
    del sys.modules["accuracy_cost"]
