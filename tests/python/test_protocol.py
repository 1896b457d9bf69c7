"""The tablet preparation, the compression, their results folders and the command line, at small
N and with the stages shortened (the paper's durations are minutes of simulated µs)."""
import dataclasses
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import healdem
from healdem import compression, tablet

SHORT = dict(n=64, seed=3, t_max1=3.0, t_max2=3.0, t0=1.0, tr1=2.0, tr2=0.5, tr3=0.5)
PKG = os.path.dirname(os.path.dirname(healdem.__file__))
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


@pytest.fixture(scope="module")
def small_tablet(tmp_path_factory):
    out = tmp_path_factory.mktemp("tablet")
    stages = tablet.prepare(out, progress=False, **SHORT)
    return out, stages


def kill_when(code, ready):
    """Run `code` in a subprocess and kill -9 it once `ready()` holds (it must not end before)."""
    p = subprocess.Popen([sys.executable, "-c", f"import sys; sys.path.insert(0, {PKG!r}); {code}"])
    try:
        deadline = time.time() + 120
        while not ready() and time.time() < deadline and p.poll() is None:
            time.sleep(0.02)
        assert p.poll() is None, "the run ended before it could be killed"
        os.kill(p.pid, signal.SIGKILL)
        p.wait()
    finally:
        if p.poll() is None:
            p.kill()


def same_state(a, b):
    return all(np.array_equal(getattr(a, k), getattr(b, k)) for k in ("pos", "vel", "angvel", "kc", "healed")) and \
        np.array_equal(a.contact_delta_max, b.contact_delta_max) and \
        [w.position for w in a.walls] == [w.position for w in b.walls]


def test_every_stage_runs_with_the_paper_s_wall_modes_and_ends_at_rest(small_tablet):
    out, stages = small_tablet
    assert list(stages["stage"]) == [s.name for s in tablet.STAGES]
    assert list(stages["ended_by"][2:]) == ["duration"] * 4
    modes = {}
    for st in tablet.STAGES:
        s = healdem.Scene.load(str(out / f"{st.name}.hdem"))
        modes[st.name] = "".join("F" if w.mode == healdem.WallMode.FIXED else "P" for w in s.walls)
    # walls x-, x+, y-, y+, z-, z+: fixed (F) or pressure-controlled (P)
    assert modes == {"1_loose": "PPPPPP", "2_sintering": "FPFPFP", "3_release": "FPFPFP", "4a_relaxation": "FPFPFP",
                     "4b_symmetric": "PPPPPP", "4c_x_fixed": "FFPPPP"}
    s, params = tablet.load_tablet(out)
    assert params["n"] == 64 and s.n == 64
    assert s.wall("x-").kc == s.wall("x+").kc == 20 * 5.0 and s.wall("y-").kc == 0.0
    assert np.all(s.kc == 0.2 * 5.0) and np.all(s.material == 1)
    # Mechanically stable: nearly at rest (Ekin/N was ~1e-11 after the lattice started), and left
    # alone for 0.5 µs more it holds together: the fixed x walls stay, no particle moves by more
    # than a hundredth of its radius, the free walls at p0 creep by less than 0.5 % (this short
    # relaxation leaves them creeping; the paper's 300 µs bring them to rest: doc/validation.md).
    assert healdem.measure.kinetic_energy(s) / s.n < 1e-15
    before, pos = healdem.measure.box(s), s.pos.copy()
    s.log = None
    s.run(100_000)
    assert healdem.measure.box(s)[0] == before[0]
    assert np.allclose(healdem.measure.box(s), before, rtol=5e-3, atol=0)
    assert np.max(np.linalg.norm(s.pos - pos, axis=1) / s.radius) < 0.01
    assert stages["volume_fraction"].iloc[1] > stages["volume_fraction"].iloc[0]  # sintering densifies
    assert np.all(stages[["lx", "ly", "lz"]].to_numpy() > 0)
    # The stage series hold the Recorder's columns.
    assert (out / "series_2_sintering.csv").exists() and (out / "stages.csv").exists()


def test_a_preparation_killed_mid_stage_resumes_to_the_same_tablet(small_tablet, tmp_path):
    ref, _ = small_tablet
    out = tmp_path / "killed"
    kill_when(f"from healdem import tablet; tablet.prepare({str(out)!r}, progress=False, checkpoint_s=0, **{SHORT!r})",
              lambda: (out / "checkpoint_3_release.hdem").exists())
    assert not (out / "tablet.hdem").exists()
    tablet.prepare(out, progress=False, **SHORT)
    assert same_state(healdem.Scene.load(str(out / "tablet.hdem")), healdem.Scene.load(str(ref / "tablet.hdem")))
    # Resuming a finished preparation returns its table at once.
    assert len(tablet.prepare(out, progress=False, **SHORT)) == len(tablet.STAGES)
    with pytest.raises(ValueError, match="other parameters"):
        tablet.prepare(out, progress=False, **{**SHORT, "seed": 4})


def test_compression_is_positive_and_healing_raises_the_peak(small_tablet, tmp_path):
    out, _ = small_tablet
    runs = {}
    for healing in ("none", "local", "preemptive"):
        series, summary = compression.compress(out, tmp_path / healing, healing=healing, tau_cos=8.0, strain=0.03,
                                               progress=False)
        runs[healing] = (series, summary)
        assert series["strain"].iloc[-1] >= 0.03 and np.all(np.diff(series["strain"]) > 0)  # compression positive
        assert series["stress"].max() > 0 and summary["sigma_max_over_sigma0"] > 0
        assert summary["elastic_slope"] > 0 and summary["elastic_fit_points"] >= 3
        assert 0 < summary["strain_at_peak"] <= series["strain"].iloc[-1]
        for key in healdem.results.SUMMARY_KEYS:
            assert key in summary, key
    assert runs["none"][1]["healing_events"] == 0 and runs["none"][1]["xi_max"] == 0
    assert runs["local"][1]["healing_events"] > 0 and 0 < runs["local"][1]["xi_max"] <= 1
    assert runs["preemptive"][1]["xi_max"] == 1.0 and runs["preemptive"][1]["healed_particles"] == 64
    # Same tablet, same start: the curves coincide until the first healing.
    none, local = runs["none"][0], runs["local"][0]
    first = local.index[local["healing_events"] > 0][0]
    assert np.array_equal(none["stress"][:first], local["stress"][:first])


def test_results_folders_round_trip(small_tablet, tmp_path):
    out, _ = small_tablet
    series, summary = compression.compress(out, tmp_path / "run", tau_cos=8.0, strain=0.01, progress=False)
    back, again = healdem.load_results(tmp_path / "run")
    assert list(back.columns) == list(series.columns)
    assert np.array_equal(back.to_numpy(float), series.to_numpy(float))  # to the last bit
    assert again["sigma_max_over_sigma0"] == summary["sigma_max_over_sigma0"]
    assert again["params"]["compression"]["tau_cos"] == 8.0 and again["params"]["tablet"]["n"] == 64
    assert (tmp_path / "run" / "stress_strain.png").stat().st_size > 1000
    assert not list(tmp_path.glob("run.*"))  # no temporary or partial folder left
    with pytest.raises(ValueError, match="is not a results folder: it has no series.csv"):
        healdem.load_results(tmp_path)
    with pytest.raises(ValueError, match="results folder .*none does not exist"):
        healdem.load_results(tmp_path / "none")


def test_a_results_folder_written_before_a_parameter_was_added_is_still_the_same_run(small_tablet, tmp_path):
    """compression.ADDED: a folder whose params.json lacks the later fields (energy, dt_tc) at the
    values that give the earlier behaviour is that run, not one "with other parameters"; so is a sweep's run
    folder name (the hash leaves such fields out)."""
    out, _ = small_tablet
    run = tmp_path / "run"
    first, _ = compression.compress(out, run, tau_cos=8.0, strain=0.01, progress=False)
    params = json.loads((run / "params.json").read_text())
    for name in compression.ADDED:
        del params["compression"][name]
    (run / "params.json").write_text(json.dumps(params))
    again, _ = compression.compress(out, run, tau_cos=8.0, strain=0.01, progress=False)  # not refused, not rerun
    assert again.equals(first)
    with pytest.raises(ValueError, match=r"holds a compression with other parameters \(theirs, these\): "
                                         r"\{'energy': \(False, True\)\}; give another --out"):
        compression.compress(out, run, tau_cos=8.0, strain=0.01, energy=True, progress=False)
    partial = tmp_path / "cut.partial"  # an interrupted run's folder, as its progress.json starts it
    partial.mkdir()
    (partial / "progress.json").write_text(json.dumps({"params": params["compression"]}))
    with pytest.raises(ValueError, match=r"cut.partial holds an interrupted compression with other parameters "
                                         r"\(theirs, these\): \{'alpha': \(0.9, 0.5\)\}; remove it"):
        compression.compress(out, tmp_path / "cut", tau_cos=8.0, strain=0.01, alpha=0.5, progress=False)
    plain = healdem.sweep.plan(tmp_path / "s", [{"alpha": 0.5}], tablet_folder=out)[0]
    older = dataclasses.asdict(compression.CompressionParams(alpha=0.5))
    for name in compression.ADDED:
        del older[name]
    assert plain.folder.name.endswith(healdem.sweep._hash({"tablet_folder": str(out.resolve()), **older}))


def test_dt_tc_sets_the_step_from_the_contact_duration_of_the_lightest_pair(small_tablet, tmp_path):
    """Δt = dt_tc · tc, tc = π √(m12/k2): half the period of the two lightest spheres on the
    unloading branch k2 (Luding 2008 eq. 4 without the dashpot), from the tablet's radii here."""
    out, _ = small_tablet
    s, tab = healdem.tablet.load_tablet(out)
    m1, m2 = tab["density"] * 4 / 3 * np.pi * np.sort(np.asarray(s.radius))[:2] ** 3
    tc = np.pi * np.sqrt(m1 * m2 / (m1 + m2) / tab["k2"])
    _, summary = compression.compress(out, tmp_path / "run", tau_cos=8.0, strain=0.01, dt_tc=0.05, progress=False)
    assert summary["time_step"] == pytest.approx(tc / 20, rel=1e-9)
    _, default = compression.compress(out, tmp_path / "tablet_dt", tau_cos=8.0, strain=0.01, progress=False)
    assert default["time_step"] == s.dt
    with pytest.raises(ValueError, match=r"dt_tc = 0.05 is invalid: must be 0 when dt is given \(dt = 1e-05 µs\)"):
        compression.CompressionParams(dt=1e-5, dt_tc=0.05)
    with pytest.raises(ValueError, match=r"dt_tc = 2.0 is invalid: must be 0 <= dt_tc <= 1"):
        compression.CompressionParams(dt_tc=2.0)


def test_an_interrupted_compression_resumes_bit_identically(small_tablet, tmp_path):
    out, _ = small_tablet
    kw = dict(healing="local", tau_cos=8.0, strain=0.02, tau_d=0.002, progress=False)
    whole, _ = compression.compress(out, tmp_path / "whole", **kw)
    rows = tmp_path / "cut.partial" / "rows.csv"
    kill_when(f"from healdem import compression; "
              f"compression.compress({str(out)!r}, {str(tmp_path / 'cut')!r}, checkpoint_s=0, **{kw!r})",
              lambda: rows.exists() and len(rows.read_text().splitlines()) >= 20)
    # The kill may fall between the rows' and the state's writes: rows beyond the state are dropped.
    import pandas as pd

    kept = pd.read_csv(rows, float_precision="round_trip")
    beyond = kept.tail(1).assign(step=kept["step"].iloc[-1] + 1000, stress=-1.0)
    pd.concat([kept, beyond]).to_csv(rows, index=False, float_format="%.17g")
    resumed, _ = compression.compress(out, tmp_path / "cut", **kw)
    assert resumed.equals(whole)


def test_a_preset_gives_defaults_that_options_given_beside_it_override(small_tablet, tmp_path):
    out, _ = small_tablet
    run = ("--tablet", str(out), "--tau-cos", "8", "--strain", "0.005")
    assert cli("compress", *run, "--out", str(tmp_path / "fast"), "--preset", "fast").returncode == 0
    assert cli("compress", *run, "--out", str(tmp_path / "mine"), "--preset", "fast", "--dt-tc", "0.1").returncode == 0
    params = {k: json.loads((tmp_path / k / "params.json").read_text())["compression"] for k in ("fast", "mine")}
    assert params["fast"]["dt_tc"] == healdem.presets.PRESETS["fast"]["dt_tc"] and params["mine"]["dt_tc"] == 0.1
    assert params["fast"]["tau_cos"] == params["mine"]["tau_cos"] == 8.0
    assert healdem.presets.preset("fast", dt_tc=0.1) == {**healdem.presets.PRESETS["fast"], "dt_tc": 0.1}
    # A time step given as dt replaces the preset's dt_tc (the two are exclusive).
    assert cli("compress", *run, "--out", str(tmp_path / "dt"), "--preset", "fast", "--dt", "4e-6").returncode == 0
    given = json.loads((tmp_path / "dt" / "params.json").read_text())["compression"]
    assert given["dt"] == 4e-6 and given["dt_tc"] == 0
    assert healdem.presets.preset("fast", dt=4e-6) == {"dt": 4e-6}
    assert healdem.presets.preset("fast", dt=0) == {**healdem.presets.PRESETS["fast"], "dt": 0}
    with pytest.raises(ValueError, match="preset = 'quick' is invalid: must be one of paper, fast, explore"):
        healdem.presets.preset("quick")
    r = cli("compress", *run, "--out", str(tmp_path / "x"), "--preset", "quick")
    assert r.returncode == 2 and "invalid choice: 'quick'" in r.stderr


def test_a_preparation_preset_relaxes_until_quiet_and_an_option_beside_it_wins(tmp_path):
    import pandas as pd

    short = [f"--{k.replace('_', '-')}={v}" for k, v in SHORT.items()]
    assert cli("prepare", "--out", str(tmp_path / "q"), "--preset", "quiet", *short).returncode == 0
    params = json.loads((tmp_path / "q" / "params.json").read_text())["params"]
    assert params["relax_quiet"] == healdem.presets.TABLET_PRESETS["quiet"]["relax_quiet"] > 0
    stages = pd.read_csv(tmp_path / "q" / "stages.csv")
    assert "quiet" in set(stages["ended_by"].iloc[3:])  # a relaxation step ended early
    assert healdem.presets.tablet_preset("quiet", relax_quiet=1e-20, n=27) == {"relax_quiet": 1e-20, "n": 27}
    with pytest.raises(ValueError, match="preset = 'fast' is invalid: must be one of paper, quiet"):
        healdem.presets.tablet_preset("fast")
    with pytest.raises(ValueError, match="relax_quiet"):
        healdem.presets.tablet_preset("quiet", relax_quiet=-1.0)
    r = cli("prepare", "--out", str(tmp_path / "x"), "--preset", "quiet", "--relax-quiet", "-1", *short)
    assert r.returncode == 2 and "relax_quiet" in r.stderr  # the option given beside the preset wins


@pytest.mark.parametrize("name", ["fast", "explore"])
def test_every_preset_runs_a_healed_compression_within_the_network_s_bound(small_tablet, tmp_path, name):
    """The presets' Δt (a fraction of tc) against the tablet's own stability bound (Scene.network_bound,
    checked by every run): a fast-healing compression runs to its strain, not refused, not stopped."""
    out, _ = small_tablet
    _, summary = compression.compress(out, tmp_path / name, **healdem.presets.preset(
        name, healing="local", tau_d=0.004, tau_cos=8.0, strain=0.02), progress=False)
    s, _ = healdem.tablet.load_tablet(out)
    assert summary["time_step"] < s.network_bound()["dt_network"]
    assert summary["healing_events"] > 0 and np.isfinite(summary["sigma_max_over_sigma0"])


def cli(*args):
    env = {**os.environ, "PYTHONPATH": PKG}
    return subprocess.run([sys.executable, "-m", "healdem", *args], capture_output=True, text=True, env=env)


def test_the_command_line_runs_and_refuses_bad_input_in_one_line(small_tablet, tmp_path):
    out, _ = small_tablet
    r = cli("compress", "--tablet", str(out), "--out", str(tmp_path / "r"), "--tau-cos", "8", "--strain", "0.005",
            "--healing", "preemptive")
    assert r.returncode == 0, r.stderr
    assert "sigma_max/sigma0 =" in r.stdout and json.loads((tmp_path / "r" / "summary.json").read_text())
    for args, message in [
        (("--tablet", str(tmp_path / "none"), "--out", str(tmp_path / "a")), "does not exist"),
        (("--tablet", str(tmp_path), "--out", str(tmp_path / "a")), "is not a tablet folder"),
        (("--tablet", str(out), "--out", str(tmp_path / "a"), "--healing", "sometimes"), "healing = 'sometimes'"),
        (("--tablet", str(out), "--out", str(tmp_path / "a"), "--tau-cos", "-1"), "tau_cos = -1.0 is invalid"),
        (("--tablet", str(out / "tablet.hdem"), "--out", str(tmp_path / "a")), f"is a file: give the tablet's folder, "
                                                                                f"the one prepare wrote ({out})"),
        (("--tablet", str(tmp_path / "r"), "--out", str(tmp_path / "a")), "is a compression's results folder, not a"),
        (("--tablet", str(out), "--out", str(tmp_path / "a"), "--dt-tc", "0.9"), "dt_tc = 0.9 is invalid: it gives dt"),
    ]:
        r = cli("compress", *args)
        assert r.returncode == 2 and message in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    corrupt = tmp_path / "corrupt"
    corrupt.mkdir()
    (corrupt / "params.json").write_text((out / "params.json").read_text())
    data = bytearray((out / "tablet.hdem").read_bytes())
    data[len(data) // 2] ^= 1
    (corrupt / "tablet.hdem").write_bytes(bytes(data))
    r = cli("compress", "--tablet", str(corrupt), "--out", str(tmp_path / "b"))
    assert r.returncode == 2 and "checksum mismatch" in r.stderr, r.stderr
    r = cli("prepare", "--out", str(tmp_path / "p"), "--n", "1")
    assert r.returncode == 2 and "n = 1 is invalid" in r.stderr
    r = cli("prepare", "--out", str(tmp_path / "p"), "--seed", "-1")
    assert r.returncode == 2 and "seed = -1 is invalid: must be an integer >= 0" in r.stderr, r.stderr
    assert not (tmp_path / "p").exists()
    r = cli("prepare", "--help")
    assert "--tr1" in r.stdout and "[µs]" in r.stdout and "(default: 200.0)" in r.stdout


def test_the_sweep_example_collects_one_row_per_run(small_tablet, tmp_path):
    import pandas as pd

    out, _ = small_tablet
    script = os.path.join(ROOT, "scripts", "sweep.py")
    env = {**os.environ, "PYTHONPATH": PKG}
    r = subprocess.run([sys.executable, script, "--out", str(tmp_path), "--tablet", str(out), "--tau-cos", "8",
                        "--strain", "0.004"], capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    table = pd.read_csv(tmp_path / "sweep.csv")
    assert len(table) == 27 and set(table["alpha"]) == {0.5, 0.9, 1.1} and set(table["k_sh"]) == {2.0, 5.0, 50.0}
    assert (table["sigma_max_over_sigma0"] > 0).all()


def test_the_fig8_script_runs_its_cases_in_parts_and_tables_them_beside_the_paper(small_tablet, tmp_path):
    import pandas as pd

    out, _ = small_tablet
    script = os.path.join(ROOT, "scripts", "fig8.py")
    env = {**os.environ, "PYTHONPATH": PKG}
    run = lambda *a: subprocess.run([sys.executable, script, "--out", str(tmp_path), "--tablet", str(out),
                                     "--tau-cos", "8", "--strain", "0.004", *a], capture_output=True, text=True,
                                    env=env)
    for cases in ("none,fast", "slow,preemptive"):
        r = run("--cases", cases)
        assert r.returncode == 0, r.stderr
    assert run("--cases", "fast,nonsense").returncode == 2
    r = run("--figure-only")
    assert r.returncode == 0, r.stderr
    table = pd.read_csv(tmp_path / "fig8.csv").set_index("case")
    assert list(table.index) == ["none", "slow", "fast", "preemptive"]
    assert table.loc["none", "gain_over_none"] == 0 and table.loc["preemptive", "paper_gain"] == 1.5
    assert table.loc["none", "healing_events"] == 0 and table.loc["fast", "detections"] > 0
    assert (tmp_path / "fig8.png").stat().st_size > 0


def test_the_yade_example_compresses_inside_yade(small_tablet, tmp_path):
    import shutil

    out, _ = small_tablet
    script = os.path.join(ROOT, "scripts", "yade", "compress_with_healing.py")
    r = subprocess.run([shutil.which("yade"), "-n", "-x", script, "--tablet", str(out), "--out", str(tmp_path / "y"),
                        "--tau-cos", "8", "--strain", "0.004"], capture_output=True, text=True, cwd=tmp_path,
                       env={**os.environ, "PYTHONPATH": PKG}, timeout=300)
    line = [x for x in r.stdout.splitlines() if x.startswith("HEALDEM_YADE_COMPRESSION")]
    assert r.returncode == 0 and line, r.stdout + r.stderr
    assert healdem.load_results(tmp_path / "y")[1]["params"]["compression"]["healing"] == "local"


QUIET = 1e-20


@pytest.fixture(scope="module")
def quiet_tablet(tmp_path_factory):
    out = tmp_path_factory.mktemp("quiet")
    return out, tablet.prepare(out, progress=False, **SHORT, relax_quiet=QUIET)


def test_relaxation_until_quiet_ends_each_relaxation_step_once_quiet_and_only_then(small_tablet, quiet_tablet):
    """relax_quiet > 0 (an economy, not the paper's protocol): a relaxation step ends before its
    length only with E_kin/N below the threshold; one that never gets there runs its length."""
    quiet = QUIET
    stages = quiet_tablet[1].set_index("stage")
    full = {"4a_relaxation": SHORT["tr1"] - SHORT["t0"], "4b_symmetric": SHORT["tr2"], "4c_x_fixed": SHORT["tr3"]}
    ended = []
    for name, length in full.items():
        row = stages.loc[name]
        if row["ended_by"] == "quiet":
            assert row["kinetic_energy"] / SHORT["n"] < quiet and row["stage_time"] < length
            ended.append(name)
        else:
            assert row["ended_by"] == "duration" and row["stage_time"] == pytest.approx(length, rel=1e-6)
    assert ended  # the short tablet is quiet by the end of 4a
    # The stages before are the paper's, untouched.
    _, paper = small_tablet
    assert stages["stage_steps"].iloc[:3].tolist() == paper["stage_steps"].iloc[:3].tolist()


def test_a_tablet_folder_written_before_a_parameter_was_added_still_counts_as_the_same_preparation(small_tablet,
                                                                                                   tmp_path):
    import shutil

    out, stages = small_tablet
    old = tmp_path / "old"
    shutil.copytree(out, old)
    params = json.loads((old / "params.json").read_text())
    for added, value in tablet.ADDED.items():
        assert params["params"].pop(added) == value
    (old / "params.json").write_text(json.dumps(params))
    again = tablet.prepare(old, progress=False, **SHORT)  # done already: nothing rerun, nothing refused
    assert again.equals(stages)


def test_a_branched_preparation_is_the_one_made_from_scratch(small_tablet, quiet_tablet, tmp_path):
    out, _ = small_tablet
    scratch_dir, scratch = quiet_tablet
    params = tablet.branch(out, tmp_path / "branch", relax_quiet=QUIET)
    branched = tablet.prepare(tmp_path / "branch", progress=False, **{k: params[k] for k in SHORT}, relax_quiet=QUIET)
    cols = ["stage", "ended_by", "stage_steps", "volume_fraction", "coordination", "lx", "ly", "lz"]
    assert branched[cols].equals(scratch[cols])
    a = healdem.Scene.load(str(scratch_dir / "tablet.hdem"))
    b = healdem.Scene.load(str(tmp_path / "branch" / "tablet.hdem"))
    assert same_state(a, b)
    with pytest.raises(ValueError, match="change.*stages from the first on"):
        tablet.branch(out, tmp_path / "other", seed=5)


def test_the_warnings_of_a_compression_s_start_are_in_its_log(small_tablet, tmp_path):
    """A kSH whose adhesive branch the time step resolves coarsely warns (engine.md), and the
    compression keeps the warning in log.txt instead of dropping it with the scene's own log."""
    out, _ = small_tablet
    compression.compress(out, tmp_path / "r", healing="preemptive", k_sh=1e7, tau_cos=8.0, strain=0.005,
                         progress=False)
    log = (tmp_path / "r" / "log.txt").read_text()
    assert "WARNING: dt = " in log and "resolves the steepest adhesive branch" in log, log
