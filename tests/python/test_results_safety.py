"""Results folders and tablets as a user meets them: nothing completed is lost, nothing foreign is
deleted, nothing reported is another tablet's, and a refused call leaves nothing that blocks its
corrected rerun (issue 20, items 3-12). Small tablets with shortened stages."""
import json
import os
import pathlib
import subprocess
import sys

import pytest

import healdem
from healdem import compression, tablet

SHORT = dict(n=64, seed=3, t_max1=3.0, t_max2=3.0, t0=1.0, tr1=2.0, tr2=0.5, tr3=0.5)
FAST = dict(tau_cos=8.0, strain=0.01, record_every=200, progress=False)
PKG = os.path.dirname(os.path.dirname(healdem.__file__))


@pytest.fixture(scope="module")
def tablets(tmp_path_factory):
    """Two different tablets (seeds 3 and 4)."""
    a = tmp_path_factory.mktemp("tablet_a")
    b = tmp_path_factory.mktemp("tablet_b")
    tablet.prepare(a, progress=False, **SHORT)
    tablet.prepare(b, progress=False, **{**SHORT, "seed": 4})
    return a, b


def cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-c", f"import sys; sys.path.insert(0, {PKG!r}); "
                           "from healdem.__main__ import main; sys.exit(main(sys.argv[1:]))", *args],
                          capture_output=True, text=True, cwd=cwd, timeout=600)


def files(folder):
    return sorted(p.name for p in pathlib.Path(folder).iterdir()) if pathlib.Path(folder).exists() else []


# ---- 3. never delete what the project did not write ------------------------------------------

def test_a_folder_holding_a_user_s_file_is_refused_and_kept(tablets, tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("my notes")
    with pytest.raises(ValueError, match="not empty"):
        compression.compress(tablets[0], out, **FAST)
    assert (out / "notes.txt").read_text() == "my notes" and files(out) == ["notes.txt"]
    assert not (tmp_path / "mine.partial").exists()


def test_a_tablet_folder_given_as_results_folder_is_refused_and_kept(tablets):
    before = files(tablets[1])
    with pytest.raises(ValueError, match="not empty"):
        compression.compress(tablets[0], tablets[1], **FAST)
    assert files(tablets[1]) == before


def test_prepare_into_a_user_s_folder_is_refused(tmp_path):
    (tmp_path / "data.csv").write_text("1,2\n")
    with pytest.raises(ValueError, match="not empty"):
        tablet.prepare(tmp_path, progress=False, **SHORT)
    assert files(tmp_path) == ["data.csv"]


# ---- 4. the tablet is part of a result's identity --------------------------------------------

def test_a_done_run_is_not_reported_for_a_missing_or_another_tablet(tablets, tmp_path):
    a, b = tablets
    out = tmp_path / "run"
    series, summary = compression.compress(a, out, **FAST)
    with pytest.raises(ValueError, match="does not exist"):
        compression.compress(tmp_path / "no_such_tablet", out, **FAST)
    with pytest.raises(ValueError, match="another tablet"):
        compression.compress(b, out, **FAST)
    assert summary["params"]["tablet_folder"] == str(pathlib.Path(a).resolve())
    again, cached = compression.compress(a, out, **FAST)  # the same tablet: the cached result
    assert cached == summary and again.equals(series)


def test_an_interrupted_run_is_not_continued_with_another_tablet(tablets, tmp_path):
    a, b = tablets
    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):  # interrupted after its first checkpoints
        _interrupt(a, out, checkpoint_s=0)
    assert (tmp_path / "run.partial" / "progress.json").exists()
    with pytest.raises(ValueError, match="another tablet"):
        compression.compress(b, out, **{**FAST, "strain": 0.03})
    resumed, _ = compression.compress(a, out, **{**FAST, "strain": 0.03})  # resumes where Ctrl-C stopped it
    assert not (tmp_path / "run.partial").exists()
    whole, _ = compression.compress(a, tmp_path / "whole", **{**FAST, "strain": 0.03})
    assert resumed.equals(whole)


def test_ctrl_c_keeps_the_run_up_to_where_it_stopped(tablets, tmp_path):
    """An interruption with checkpoints far apart (the default 300 s) loses nothing: the state
    and rows of the record it stopped at are saved on the way out."""
    import time

    import pandas as pd

    started = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        _interrupt(tablets[0], tmp_path / "run", at=40)
    elapsed = time.monotonic() - started
    kept = pd.read_csv(tmp_path / "run.partial" / "rows.csv")
    progress = json.loads((tmp_path / "run.partial" / "progress.json").read_text())
    assert len(kept) == 40 and "interrupted at strain" in progress["log"][-1]
    # the wall clock of those 40 records is kept too (it was lost: 0 s without a periodic checkpoint)
    assert 0 < progress["wall_clock_s"] <= elapsed
    assert progress["steps_done"] == kept["step"].iloc[-1] - progress["ref"]["step0"]  # a sweep's time left
    resumed, summary = compression.compress(tablets[0], tmp_path / "run", **{**FAST, "strain": 0.03})
    assert summary["wall_clock_s"] > progress["wall_clock_s"]
    whole, _ = compression.compress(tablets[0], tmp_path / "whole", **{**FAST, "strain": 0.03})
    assert resumed.equals(whole)


def test_vtk_snapshots_of_a_compression_land_in_its_results_folder(tablets, tmp_path):
    from healdem import vtk

    series, _ = compression.compress(tablets[0], tmp_path / "run", vtk_every=2000, **FAST)
    s, _ = tablet.load_tablet(tablets[0])
    files = sorted((tmp_path / "run" / "vtk").glob("particles_*.vtp"))
    steps = [int(vtk.read_vtp(f)["step"][0]) for f in files]
    assert steps[0] == s.step  # the initial state
    assert steps == sorted(steps) and len(steps) >= 3 and steps[-1] == series["step"].iloc[-1]
    assert (tmp_path / "run" / "vtk" / "series.pvd").exists() and not (tmp_path / "run.partial").exists()


def _interrupt(folder, out, at=3, **kw):
    """A compression stopped by Ctrl-C at its record number `at` (kw: compress's options)."""
    calls = [0]
    real = compression.record

    def record(s, ref):
        calls[0] += 1
        if calls[0] == at:
            raise KeyboardInterrupt
        return real(s, ref)

    compression.record = record
    try:
        compression.compress(folder, out, **{**FAST, "strain": 0.03, **kw})
    finally:
        compression.record = real


# ---- 5. a kill between the last stage and tablet.hdem ------------------------------------------

def test_prepare_remakes_a_missing_tablet_hdem_from_the_last_stage(tablets, tmp_path):
    import shutil

    copy = tmp_path / "t"
    shutil.copytree(tablets[0], copy)
    (copy / "tablet.hdem").unlink()
    with pytest.raises(ValueError, match="not finished"):
        tablet.load_tablet(copy)
    tablet.prepare(copy, progress=False, **SHORT)
    assert (copy / "tablet.hdem").read_bytes() == (pathlib.Path(tablets[0]) / "tablet.hdem").read_bytes()
    (copy / "tablet.hdem").unlink()
    (copy / "4c_x_fixed.hdem").unlink()
    with pytest.raises(ValueError, match="nothing to make the tablet from"):
        tablet.prepare(copy, progress=False, **SHORT)


# ---- 6, 10, 11: refused up front, leaving nothing behind ---------------------------------------

def test_an_unreachable_strain_is_refused_with_the_reachable_maximum(tablets, tmp_path):
    s, _ = tablet.load_tablet(tablets[0])
    length = s.wall("x+").position - s.wall("x-").position
    reachable = 2 * 0.04 / length  # each wall moves in by at most a_cos (= 0.04 mm by default)
    with pytest.raises(ValueError, match=f"at most 2 a_cos / L0 = {reachable:.4g}"):
        compression.compress(tablets[0], tmp_path / "r", **{**FAST, "strain": 1.01 * reachable})
    assert files(tmp_path) == []


@pytest.mark.parametrize("kw, words", [
    (dict(dt=1.0), "dt = 1 µs is invalid: above this tablet's stability bound"),
    (dict(k_sh="5"), "k_sh = '5' is invalid: must be a number"),
    (dict(threads=0), "threads = 0 is invalid"),
    (dict(checkpoint_s=-1.0), "checkpoint_s = -1.0 is invalid"),
    (dict(healing="fast"), "healing = 'fast' is invalid"),
])
def test_bad_compressions_are_refused_before_writing(tablets, tmp_path, kw, words):
    with pytest.raises(ValueError) as e:
        compression.compress(tablets[0], tmp_path / "r", **{**FAST, **kw})
    assert words in str(e.value)
    assert files(tmp_path) == []


def test_a_refused_preparation_does_not_block_its_corrected_rerun(tmp_path):
    out = tmp_path / "p5"
    with pytest.raises(ValueError, match="phi_f"):
        tablet.prepare(out, progress=False, **{**SHORT, "phi_f": 2.0})
    assert not out.exists()
    with pytest.raises(ValueError, match="radius_min = 0.01 is invalid: must be < radius_mean"):
        tablet.prepare(out, progress=False, **{**SHORT, "radius_min": 0.01})
    assert not out.exists()


def test_a_corrupt_params_json_is_named(tablets, tmp_path):
    import shutil

    copy = tmp_path / "t"
    shutil.copytree(tablets[0], copy)
    (copy / "params.json").write_text('{"params": {"n": 64,')
    with pytest.raises(ValueError, match=r"params.json is unreadable or corrupt"):
        tablet.load_tablet(copy)


def test_what_is_not_a_tablet_is_refused(tmp_path):
    s = healdem.Scene()
    s.add_material(healdem.HealMat())
    s.add_spheres([[0.01 + 0.02 * i, 0.02, 0.02] for i in range(2)], [0.005] * 2)
    s.set_box([0, 0, 0], [0.05, 0.04, 0.04])
    s.engines = [healdem.ForceResetter(), healdem.Collider(), healdem.InteractionLoop(),
                 healdem.WallController(), healdem.NewtonIntegrator()]
    s.dt = 5e-6
    folder = tmp_path / "loose"
    folder.mkdir()
    s.save(str(folder / "tablet.hdem"))
    (folder / "params.json").write_text(json.dumps({"params": {"n": 2, "k2": 5.0, "radius_mean": 0.005}}))
    with pytest.raises(ValueError, match=r"no particle touches another \(C = 0\)"):
        tablet.load_tablet(folder)


# ---- 7, 8, 9: one return shape, one instant, strict JSON, the run never lost --------------------

def test_fresh_and_cached_runs_return_the_same_shape(tablets, tmp_path):
    series, fresh = compression.compress(tablets[0], tmp_path / "r", **FAST)
    again, cached = compression.compress(tablets[0], tmp_path / "r", **FAST)
    assert fresh == cached and "params" in fresh and again.equals(series)


def test_a_record_takes_every_length_at_the_instant_of_its_stresses(tablets, tmp_path):
    series, _ = compression.compress(tablets[0], tmp_path / "r", **FAST)
    s, _ = tablet.load_tablet(tablets[0])
    volume = (4 / 3 * 3.141592653589793 * s.radius**3).sum()
    assert (series["lx"] == series["x_plus"] - series["x_minus"]).all()
    nu = volume / (series["lx"] * series["ly"] * series["lz"])
    assert (abs(nu - series["volume_fraction"]) <= 1e-14).all()


def test_tau_d_0_runs_and_keeps_its_results(tablets, tmp_path):
    import matplotlib.pyplot as plt

    open_before = plt.get_fignums()
    series, summary = compression.compress(tablets[0], tmp_path / "r", healing="local", tau_d=0.0, **FAST)
    assert (tmp_path / "r" / "stress_strain.png").exists()
    assert plt.get_fignums() == open_before  # drawn and closed: a sweep worker's figures do not pile up
    assert "every step" in (tmp_path / "r" / "log.txt").read_text()
    assert files(tmp_path) == ["r"]


def test_no_elastic_slope_is_null_in_json_with_a_warning(tablets, tmp_path):
    _, summary = compression.compress(tablets[0], tmp_path / "r", **{**FAST, "record_every": 20000})
    text = (tmp_path / "r" / "summary.json").read_text()
    assert "NaN" not in text and json.loads(text)["elastic_slope"] is None
    assert "warning: no elastic slope" in (tmp_path / "r" / "log.txt").read_text()


def test_a_figure_that_fails_costs_nothing(tablets, tmp_path, monkeypatch):
    def broken(*a, **k):
        raise ZeroDivisionError("a bug in the figure")

    monkeypatch.setattr(compression, "figure", broken)
    series, summary = compression.compress(tablets[0], tmp_path / "r", **FAST)
    assert len(series) > 0 and not (tmp_path / "r" / "stress_strain.png").exists()
    assert "stress_strain.png not drawn: ZeroDivisionError" in (tmp_path / "r" / "log.txt").read_text()


# ---- 11, 12: the command line ----------------------------------------------------------------

@pytest.mark.parametrize("args, words", [
    (["--dt", "1"], "dt = 1 µs is invalid"),
    (["--threads", "0"], "threads = 0 is invalid"),
    (["--checkpoint-s", "-1"], "checkpoint_s = -1.0 is invalid"),
])
def test_the_cli_refuses_in_one_line_with_status_2(tablets, tmp_path, args, words):
    r = cli("compress", "--tablet", str(tablets[0]), "--out", str(tmp_path / "r"), *args)
    assert r.returncode == 2 and words in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert files(tmp_path) == []


def test_the_cli_refuses_an_impossible_out_in_one_line(tablets, tmp_path):
    (tmp_path / "file").write_text("x")
    r = cli("compress", "--tablet", str(tablets[0]), "--out", str(tmp_path / "file" / "r"))
    assert r.returncode == 2 and "is not a folder" in r.stderr and "Traceback" not in r.stderr
    os.chmod(tmp_path / "file", 0o644)
    locked = tmp_path / "locked"
    locked.mkdir()
    os.chmod(locked, 0o500)
    try:
        if os.access(locked, os.W_OK):
            pytest.skip("running as a user who may write anywhere")
        r = cli("compress", "--tablet", str(tablets[0]), "--out", str(locked / "r"))
        assert r.returncode == 2 and "not writable" in r.stderr
    finally:
        os.chmod(locked, 0o700)


def test_help_shows_every_default():
    for command in ("prepare", "compress"):
        text = cli(command, "--help").stdout
        options = [line.split()[0] for line in text.splitlines() if line.strip().startswith("--")]
        blocks = text.split("\n  --")[1:]
        assert options and all("default" in b for b in blocks if not b.startswith(("out", "tablet", "help"))), text


def test_the_cli_reports_a_run_without_elastic_slope_as_done(tablets, tmp_path):
    r = cli("compress", "--tablet", str(tablets[0]), "--out", str(tmp_path / "r"), "--tau-cos", "8",
            "--strain", "0.01", "--record-every", "20000")
    assert r.returncode == 0 and "elastic slope none" in r.stdout, r.stderr


def test_a_preparation_stopped_by_its_dt_says_why_and_its_corrected_rerun_starts_afresh(tmp_path):
    """A dt above the bound of the contact network that forms in the sintering (not known before
    the network exists) stops the preparation with its reason in log.txt; the rerun with a
    corrected dt is not refused for its other parameters but starts afresh in the folder, and gives
    the tablet a fresh folder gives."""
    tiny = dict(n=27, t_max1=2.0, t_max2=2.0, t0=0.5, tr1=1.0, tr2=0.2, tr3=0.2)
    out = tmp_path / "t"
    for _ in range(2):  # stopped again the same way: a resume of the same parameters meets the same bound
        with pytest.raises(healdem.UnstableRunError, match="above the stability bound of the contact network") as e:
            tablet.prepare(out, progress=False, dt=3e-4, **tiny)
        assert "force_dt" not in str(e.value)  # the protocol never runs above the bound
    assert "2_sintering: stopped: dt = 0.0003 µs is above the stability bound" in (out / "log.txt").read_text()
    tablet.prepare(out, progress=False, dt=2e-5, **tiny)
    log = (out / "log.txt").read_text()
    assert "started afresh with other parameters (theirs, these): {'dt': (0.0003, 2e-05)}" in log
    tablet.prepare(tmp_path / "fresh", progress=False, dt=2e-5, **tiny)
    here, fresh = (healdem.Scene.load(str(d / "tablet.hdem")) for d in (out, tmp_path / "fresh"))
    assert (here.pos == fresh.pos).all()
    with pytest.raises(ValueError, match="holds a preparation with other parameters"):  # a finished one is kept
        tablet.prepare(out, progress=False, dt=1e-5, **tiny)


def test_a_preparation_keeps_its_stages_warnings_in_its_log(tmp_path):
    """A dt 18 times the recommended one runs (stable) but warns; the warning reaches log.txt,
    stage by stage, instead of being dropped with the scene's own log."""
    tiny = dict(n=27, t_max1=2.0, t_max2=2.0, t0=0.5, tr1=1.0, tr2=0.2, tr3=0.2)
    tablet.prepare(tmp_path / "t", progress=False, dt=1e-4, **tiny)
    log = (tmp_path / "t" / "log.txt").read_text()
    assert "1_loose: WARNING: dt = 0.0001 µs is 18.41 times the recommended" in log, log
