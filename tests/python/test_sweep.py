"""Sweeps (healdem.sweep, `python3 -m healdem sweep`): the runs a grid, zipped lists or a table
make, tablets shared, resumption after a kill, a failing run reported while the others finish,
Ctrl-C, the Dask path, the table. Tiny tablets and runs."""
import csv
import json
import os
import signal
import subprocess
import sys
import time

import pytest

import healdem
from healdem import sweep

PKG = os.path.dirname(os.path.dirname(healdem.__file__))
TINY = {"n": 27, "t_max1": 2.0, "t_max2": 2.0, "t0": 0.5, "tr1": 1.0, "tr2": 0.2, "tr3": 0.2}
RUN = {"tau_cos": 4.0, "strain": 0.005, "record_every": 200}


def test_grid_zip_and_rows_expand_to_their_product_on_top_of_the_fixed_values():
    runs = sweep.expand(grid={"alpha": ["0.5", "0.9"], "healing": ["local"]},
                        zipped={"tau_d": [0.004, 2.0], "k_sh": [5.0, 50.0]},
                        rows=[{"seed": "1"}, {"seed": "2"}], fixed={"tau_cos": 8.0})
    assert len(runs) == 2 * 2 * 2
    assert {(r["alpha"], r["tau_d"], r["k_sh"], r["seed"]) for r in runs} == {
        (a, t, k, s) for a in (0.5, 0.9) for t, k in ((0.004, 5.0), (2.0, 50.0)) for s in (1, 2)}
    assert all(r["tau_cos"] == 8.0 and r["healing"] == "local" and isinstance(r["seed"], int) for r in runs)


@pytest.mark.parametrize("kw, words", [
    (dict(grid={"alpah": [0.9]}), "'alpah' is not a parameter of a sweep"),
    (dict(grid={"seed": ["1.5"]}), "seed = '1.5' is invalid: must be an integer"),
    (dict(zipped={"alpha": [1, 2], "k_sh": [1]}), "zipped lists of unequal lengths"),
])
def test_bad_sweeps_are_refused_naming_what_is_wrong(kw, words):
    with pytest.raises(ValueError, match=words):
        sweep.expand(**kw)


def test_runs_that_need_the_same_tablet_share_it(tmp_path):
    plans = sweep.plan(tmp_path, sweep.expand(grid={"seed": [1, 2], "alpha": [0.5, 0.9]}), prepare=TINY)
    assert len(plans) == 4 and len({r.tablet for r in plans}) == 2
    assert len({r.folder for r in plans}) == 4
    with pytest.raises(ValueError, match="tablet parameters"):
        sweep.plan(tmp_path, sweep.expand(grid={"seed": [1, 2]}), tablet_folder=tmp_path)


def _terminal_signals():
    # Ctrl-C reaches the command as at a terminal: a CI job may start its processes with SIGINT
    # ignored, which Python (rightly) keeps.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def cli(*args, **kw):
    return subprocess.Popen([sys.executable, "-c", f"import sys; sys.path.insert(0, {PKG!r}); "
                             "from healdem.__main__ import main; sys.exit(main(sys.argv[1:]))", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_terminal_signals, **kw)


def sweep_args(out, *extra):
    args = ["sweep", "--out", str(out), "--workers", "2", "--grid", "seed=1,2", "--grid", "healing=none,local"]
    for k, v in TINY.items():
        args += ["--prepare", f"{k}={v}"]
    for k, v in RUN.items():
        args += ["--set", f"{k}={v}"]
    return args + list(extra)


def test_a_sweep_killed_mid_run_resumes_without_rerunning_what_was_done(tmp_path):
    out = tmp_path / "S"
    whole = sweep.run(tmp_path / "W", prepare=TINY, grid={"seed": [1, 2], "healing": ["none", "local"]},
                      fixed={**RUN, "strain": 0.02}, workers=2, progress=False)
    p = cli(*sweep_args(out, "--set", "strain=0.02", "--checkpoint-s", "0"), start_new_session=True)
    deadline = time.time() + 300
    while time.time() < deadline and len(list(out.glob("runs/*/result/summary.json"))) < 1:
        time.sleep(0.05)
    os.killpg(p.pid, signal.SIGKILL)  # the sweep and its workers, as a machine's crash would
    p.wait()
    done_before = {f.parent.parent.name: f.stat().st_mtime_ns for f in out.glob("runs/*/result/summary.json")}
    assert 1 <= len(done_before) < 4
    r = cli(*sweep_args(out, "--set", "strain=0.02"))
    _, err = r.communicate(timeout=300)
    assert r.returncode == 0, err
    after = {f.parent.parent.name: f.stat().st_mtime_ns for f in out.glob("runs/*/result/summary.json")}
    assert all(after[k] == t for k, t in done_before.items())  # not rerun
    table = healdem.load_sweep(out)
    cols = ["seed", "healing", "sigma_max_over_sigma0", "strain_at_peak", "steps", "healing_events"]
    key = ["seed", "healing"]
    assert table[cols].sort_values(key).reset_index(drop=True).equals(
        whole[cols].sort_values(key).reset_index(drop=True))


def test_a_failing_run_is_reported_while_the_others_finish(tmp_path):
    with pytest.raises(sweep.SweepFailed) as e:
        sweep.run(tmp_path, prepare=TINY, zipped={"dt": [0.0, 1.0, 0.0], "alpha": [0.5, 0.9, 1.1]},
                  fixed={**RUN, "healing": "local"}, workers=2, progress=False)
    table = healdem.load_sweep(tmp_path)
    assert list(table["status"]) == ["done", "failed", "done"]
    with open(tmp_path / "sweep.csv") as f:  # counts written as integers, a failed run's left empty
        written = list(csv.DictReader(f))
    assert written[0]["steps"].isdigit() and written[1]["steps"] == ""
    assert "dt = 1 µs is invalid" in table["error"][1]
    assert len(e.value.failed) == 1 and str(e.value.failed[0]).endswith(table["folder"][1])
    status = json.loads((tmp_path / table["folder"][1] / "status.json").read_text())
    assert "Traceback" in status["traceback"]
    r = cli("sweep", "--out", str(tmp_path), *sum((["--prepare", f"{k}={v}"] for k, v in TINY.items()), []),
            "--zip", "dt=0,1,0", "--zip", "alpha=0.5,0.9,1.1", "--set", "healing=local",
            *sum((["--set", f"{k}={v}"] for k, v in RUN.items()), []))
    _, err = r.communicate(timeout=300)
    assert r.returncode == 1 and "1 run(s) failed" in err and "Traceback" not in err


def stopped_sweep(out, signum, group=False):
    """A sweep sent `signum` once a run has stepped (checkpointing at every record: a signal that
    lands while a run still loads its tablet stops it with nothing to keep, a race on a busy
    machine), or with `group` its whole process group, the workers too; returns the process,
    ended, and its stderr."""
    p = cli(*sweep_args(out, "--set", "strain=0.03", "--set", "tau_cos=40", "--checkpoint-s", "0"),
            start_new_session=group)
    deadline = time.time() + 300
    while time.time() < deadline and not list(out.glob("runs/*/result.partial/checkpoint.hdem")):
        time.sleep(0.05)
    if group:
        os.killpg(p.pid, signum)
    else:
        p.send_signal(signum)
    _, err = p.communicate(timeout=120)
    return p, err


def run_statuses(out):
    return {json.loads(f.read_text())["status"] for f in out.glob("runs/*/status.json")}


def test_ctrl_c_stops_the_sweep_in_one_line_and_a_rerun_completes_it(tmp_path):
    out = tmp_path / "S"
    p, err = stopped_sweep(out, signal.SIGINT)
    assert p.returncode == 130 and "interrupted" in err and "Traceback" not in err, err
    assert len(err.strip().splitlines()[-1]) < 200
    statuses = run_statuses(out)
    assert statuses <= {"interrupted", "done"} and "interrupted" in statuses
    assert list(out.glob("runs/*/result.partial/checkpoint.hdem"))  # each stopped run kept its state
    r = cli(*sweep_args(out, "--set", "strain=0.03", "--set", "tau_cos=40"))
    _, err = r.communicate(timeout=300)
    assert r.returncode == 0, err
    table = healdem.load_sweep(out)
    assert len(table) == 4 and (table["status"] == "done").all()
    assert "resumed at step" in "".join(f.read_text() for f in out.glob("runs/*/result/log.txt"))


def test_kill_stops_the_sweep_and_its_workers_as_ctrl_c_does(tmp_path):
    """SIGTERM to the sweep (`kill PID`, a batch system's stop) ends it in one line with its
    workers' runs checkpointed, not with the sweep gone and its workers left running."""
    out = tmp_path / "S"
    p, err = stopped_sweep(out, signal.SIGTERM)
    assert p.returncode == 130 and "interrupted" in err and "Traceback" not in err, err
    statuses = run_statuses(out)
    assert "interrupted" in statuses and "running" not in statuses


def test_a_batch_systems_stop_of_every_process_keeps_every_run(tmp_path):
    """SIGTERM to the sweep and its workers at once (a batch system's stop of a job): each worker
    then has two stop requests, its own and the sweep's, and must still save its run and write
    its status, not be cut off by the second."""
    out = tmp_path / "S"
    p, err = stopped_sweep(out, signal.SIGTERM, group=True)
    assert p.returncode == 130 and "interrupted" in err and "Traceback" not in err, err
    statuses = run_statuses(out)
    assert statuses <= {"interrupted", "done"} and "interrupted" in statuses
    assert list(out.glob("runs/*/result.partial/checkpoint.hdem"))


def test_a_second_sweep_in_the_same_folder_is_refused(tmp_path):
    import fcntl

    tmp_path.mkdir(exist_ok=True)
    with open(tmp_path / ".lock", "a+") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        with pytest.raises(ValueError, match="in use by another sweep"):
            sweep.run(tmp_path, prepare=TINY, grid={"seed": [1]}, fixed=RUN, workers=1, progress=False)


def test_the_dask_path_gives_the_local_table(tmp_path):
    distributed = pytest.importorskip("distributed")
    grid = {"healing": ["none", "local"], "alpha": [0.5, 0.9]}
    local = sweep.run(tmp_path / "L", prepare=TINY, grid=grid, fixed=RUN, workers=2, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as c:
        with distributed.Client(c) as client:
            dask = sweep.run(tmp_path / "D", prepare=TINY, grid=grid, fixed=RUN, scheduler=client, progress=False)
    cols = ["healing", "alpha", "sigma_max_over_sigma0", "strain_at_peak", "elastic_slope", "healing_events", "steps"]
    assert dask[cols].equals(local[cols])


def test_the_table_round_trips_and_a_rerun_with_added_values_runs_only_those(tmp_path):
    first = sweep.run(tmp_path, prepare=TINY, grid={"alpha": [0.5]}, fixed={**RUN, "healing": "local"},
                      workers=1, progress=False)
    loaded = healdem.load_sweep(tmp_path)
    assert list(loaded.columns[:1]) == ["alpha"] and loaded["sigma_max_over_sigma0"].equals(
        first["sigma_max_over_sigma0"])
    stamp = {f: f.stat().st_mtime_ns for f in tmp_path.glob("runs/*/result/summary.json")}
    more = sweep.run(tmp_path, prepare=TINY, grid={"alpha": [0.5, 0.9]}, fixed={**RUN, "healing": "local"},
                     workers=1, progress=False)
    assert len(more) == 2 and (more["status"] == "done").all()
    assert all(f.stat().st_mtime_ns == t for f, t in stamp.items())
    assert len(list(tmp_path.glob("tablets/*"))) == 1


def test_a_folder_of_someone_else_s_is_refused_as_sweep_folder(tmp_path):
    (tmp_path / "thesis.tex").write_text("x")
    with pytest.raises(ValueError, match="not empty"):
        sweep.run(tmp_path, prepare=TINY, grid={"seed": [1]}, fixed=RUN, workers=1, progress=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["thesis.tex"]


def test_the_progress_shows_as_many_runs_running_as_there_are_workers_and_the_rest_queued(capsys):
    from types import SimpleNamespace

    plans = [SimpleNamespace(folder=f"r{i}", tablet="t") for i in range(8)]
    status = {r.folder: "queued" for r in plans}
    status["r0"] = "done"
    bar = sweep._Bar(plans, status, progress=True, slots=2)
    bar.update()
    bar.close()
    shown = capsys.readouterr().err
    assert "1 done, 2 running, 5 queued, 0 failed" in shown


def test_the_sweep_command_takes_a_preset_below_its_own_values(tmp_path):
    from healdem.__main__ import main

    common = ["--workers", "1", "--preset", "fast"]
    for name, value in {**TINY, **RUN}.items():
        common += ["--prepare" if name in TINY else "--set", f"{name}={value}"]
    assert main(["sweep", "--out", str(tmp_path / "a"), "--grid", "alpha=0.5,0.9", *common]) == 0
    assert main(["sweep", "--out", str(tmp_path / "b"), "--grid", "dt_tc=0.1", *common]) == 0
    assert main(["sweep", "--out", str(tmp_path / "c"), "--grid", "dt=4e-6", *common]) == 0  # dt replaces dt_tc
    a, b, c = (healdem.load_sweep(tmp_path / k) for k in "abc")
    assert (a["dt_tc"] == healdem.presets.PRESETS["fast"]["dt_tc"]).all() and list(b["dt_tc"]) == [0.1]
    assert list(c["dt"]) == [4e-6] and "dt_tc" not in c  # the preset's dt_tc not applied


def test_the_time_left_counts_from_a_run_s_last_checkpoint(tmp_path):
    from types import SimpleNamespace

    run = SimpleNamespace(result=tmp_path / "r" / "result")
    assert sweep._steps_done(run) == 0.0  # not started: every step is left
    (tmp_path / "r" / "result.partial").mkdir(parents=True)
    (tmp_path / "r" / "result.partial" / "progress.json").write_text('{"steps_done": 1234}')
    assert sweep._steps_done(run) == 1234.0


def test_a_narrower_command_reuses_the_earlier_runs_and_says_which_it_leaves_out(tmp_path, capsys):
    """A command with one value where an earlier one had two names its folders otherwise (nothing
    varies): it still finds the run done, and says that the other stays out of its table."""
    sweep.run(tmp_path, prepare=TINY, grid={"alpha": [0.5, 0.9]}, fixed=RUN, workers=1, progress=False)
    done = {f: f.stat().st_mtime_ns for f in tmp_path.glob("runs/*/result/summary.json")}
    narrower = sweep.run(tmp_path, prepare=TINY, grid={"alpha": [0.5]}, fixed=RUN, workers=1)
    assert len(narrower) == 1 and len(list((tmp_path / "runs").iterdir())) == 2  # no new run folder
    assert "1 run(s) of earlier commands" in capsys.readouterr().err
    again = sweep.run(tmp_path, prepare=TINY, grid={"alpha": [0.5, 0.9]}, fixed=RUN, workers=1, progress=False)
    assert len(again) == 2 and (again["status"] == "done").all()
    assert {f: f.stat().st_mtime_ns for f in tmp_path.glob("runs/*/result/summary.json")} == done  # nothing rerun
