"""kill -9 at seeded moments of a preparation, a compression and a sweep (issue 23 part 4): real
SIGKILLs of real processes, several kill points each, some in the middle of a checkpoint write
(the temporary half-written when the process dies). Running the same call again resumes from the
last checkpoint, losing at most one checkpoint interval, and ends with what an uninterrupted run
gives, bit for bit. Tiny tablets and runs; checkpoints at every check (checkpoint_s = 0)."""
import json
import os
import pathlib
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import healdem
from healdem import compression, tablet

PKG = os.path.dirname(os.path.dirname(healdem.__file__))
TINY = {"n": 27, "t_max1": 2.0, "t_max2": 2.0, "t0": 0.5, "tr1": 1.0, "tr2": 0.2, "tr3": 0.2}
RUN = dict(tau_cos=4.0, strain=0.02, record_every=200, progress=False)
RNG = np.random.default_rng(23)  # the kill points: drawn once, the same at every run of the tests

# A child that runs `call` and SIGKILLs itself at the k-th `mode` event, writing the step it died
# at first: "check" (the run's periodic check: a record, or a preparation's stage check), "save"
# (inside Scene.save: the state written to its temporary, half of it kept, then the kill: a kill
# during the checkpoint write), "rows" (the same inside the compression's rows.csv write).
KILLER = """
import os, signal, sys, pathlib, contextlib
sys.path.insert(0, {pkg!r})
import healdem
from healdem import _healdem as hd, compression, measure, tablet
mode, k, died = {mode!r}, {k!r}, pathlib.Path({died!r})
count, scene = [0], [None]

def die(step):
    died.write_text(str(step))
    os.kill(os.getpid(), signal.SIGKILL)

def hit():
    count[0] += 1
    return count[0] == k

if mode == "check":
    real_ke, real_record = measure.kinetic_energy, compression.record
    def kinetic_energy(s):              # a preparation's stage check
        if hit(): die(s.step)
        return real_ke(s)
    def record(s, ref):                 # a compression's record
        if hit(): die(s.step)
        return real_record(s, ref)
    measure.kinetic_energy = kinetic_energy if {kind!r} == "prepare" else real_ke
    compression.record = record if {kind!r} == "compress" else real_record
elif mode == "save":
    real_save = hd.Scene.save
    def save(self, path):
        if hit():
            tmp = f"{{path}}.tmp.{{os.getpid()}}"
            real_save(self, tmp)
            os.truncate(tmp, os.path.getsize(tmp) // 2)
            die(self.step)
        return real_save(self, path)
    hd.Scene.save = save
elif mode == "rows":
    real_atomic = compression.atomic_path
    @contextlib.contextmanager
    def atomic_path(path):
        with real_atomic(path) as tmp:
            yield tmp
            if hit():
                os.truncate(tmp, os.path.getsize(tmp) // 2)
                died.write_text("rows")
                os.kill(os.getpid(), signal.SIGKILL)
    compression.atomic_path = atomic_path
{call}
raise SystemExit("the kill point was never reached")
"""


def kill_at(kind, mode, k, call, tmp_path):
    died = tmp_path / f"died_{kind}_{mode}_{k}"
    code = KILLER.format(pkg=PKG, mode=mode, k=int(k), died=str(died), kind=kind, call=textwrap.dedent(call))
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == -signal.SIGKILL, f"status {r.returncode}: {r.stderr[-2000:]}"
    text = died.read_text()
    return None if text == "rows" else int(text)


def latest_state_step(folder, pattern):
    """The step of the newest complete state among `pattern` in `folder` (each must load)."""
    steps = [healdem.Scene.load(str(p)).step for p in pathlib.Path(folder).glob(pattern)]
    return max(steps) if steps else None


def no_temporaries(folder):
    return [p.name for p in pathlib.Path(folder).rglob("*") if ".tmp" in p.name and
            not p.name.endswith(f".tmp.{os.getpid()}")]


@pytest.fixture(scope="module")
def whole_tablet(tmp_path_factory):
    out = tmp_path_factory.mktemp("whole") / "t"
    tablet.prepare(out, progress=False, checkpoint_s=0, **TINY)
    return out


@pytest.fixture(scope="module")
def whole_run(whole_tablet, tmp_path_factory):
    out = tmp_path_factory.mktemp("whole") / "r"
    compression.compress(whole_tablet, out, checkpoint_s=0, **RUN)
    return out


def same_tablet(a, b):
    x, y = healdem.Scene.load(str(a / "tablet.hdem")), healdem.Scene.load(str(b / "tablet.hdem"))
    for k in ("pos", "vel", "angvel", "force", "torque", "kc", "healed", "contact_pairs", "contact_delta_max",
              "contact_xi"):
        assert np.array_equal(getattr(x, k), getattr(y, k)), k
    assert (x.step, x.time) == (y.step, y.time)
    assert [(w.position, w.velocity, w.load) for w in x.walls] == [(w.position, w.velocity, w.load) for w in y.walls]
    for stage in tablet.STAGES:
        name = f"series_{stage.name}.csv"
        assert (a / name).read_bytes() == (b / name).read_bytes(), name


PREPARE_KILLS = [("check", int(RNG.integers(5, 60))), ("check", int(RNG.integers(60, 250))),
                 ("save", int(RNG.integers(3, 200)))]


@pytest.mark.parametrize("mode, k", PREPARE_KILLS, ids=[f"{m}{k}" for m, k in PREPARE_KILLS])
def test_a_preparation_killed_at_any_moment_resumes_to_the_same_tablet(whole_tablet, tmp_path, mode, k):
    out = tmp_path / "t"
    died = kill_at("prepare", mode, k, f"tablet.prepare({str(out)!r}, progress=False, checkpoint_s=0, **{TINY!r})",
                   tmp_path)
    assert not (out / "tablet.hdem").exists()
    kept = latest_state_step(out, "*.hdem")          # every state left loads; the newest one:
    assert kept is not None and 0 <= died - kept <= tablet.CHECK_EVERY, (died, kept)
    tablet.prepare(out, progress=False, checkpoint_s=0, **TINY)
    same_tablet(out, whole_tablet)
    assert not no_temporaries(out) or mode == "save"  # a killed save's temporary: removed when stale
    assert "resumed at" in (out / "log.txt").read_text() or died - kept <= tablet.CHECK_EVERY


COMPRESS_KILLS = [("check", int(RNG.integers(2, 50))), ("check", int(RNG.integers(50, 100))),
                  ("save", int(RNG.integers(2, 100))), ("rows", int(RNG.integers(2, 100)))]


@pytest.mark.parametrize("mode, k", COMPRESS_KILLS, ids=[f"{m}{k}" for m, k in COMPRESS_KILLS])
def test_a_compression_killed_at_any_moment_resumes_bit_identically(whole_tablet, whole_run, tmp_path, mode, k):
    out = tmp_path / "r"
    died = kill_at("compress", mode, k, f"compression.compress({str(whole_tablet)!r}, {str(out)!r}, checkpoint_s=0, "
                                        f"**{RUN!r})", tmp_path)
    partial = tmp_path / "r.partial"
    kept = healdem.Scene.load(str(partial / "checkpoint.hdem")).step
    step0 = json.loads((partial / "progress.json").read_text())["ref"]["step0"]
    if died is None:                                  # inside the k-th rows.csv write: the state is record k-1's
        died = step0 + k * RUN["record_every"]
    assert 0 <= died - kept <= RUN["record_every"], (died, kept)
    compression.compress(whole_tablet, out, checkpoint_s=0, **RUN)
    assert (out / "series.csv").read_bytes() == (whole_run / "series.csv").read_bytes()
    assert f"resumed at step {kept - step0}," in (out / "log.txt").read_text()
    a, b = json.loads((out / "summary.json").read_text()), json.loads((whole_run / "summary.json").read_text())
    for key in ("wall_clock_s", "ms_per_step"):
        a.pop(key), b.pop(key)
    assert a == b and not partial.exists()


# ---- a sweep: the sweep process and its workers killed at once, as by a crash -----------------

SWEEP_RUN = {"tau_cos": 8.0, "strain": 0.03, "record_every": 200}


def sweep_cli(out, tab, checkpoint_s=None):
    args = ["sweep", "--out", str(out), "--tablet", str(tab), "--workers", "2", "--grid", "healing=none,local",
            "--grid", "alpha=0.5,0.9"]
    for key, v in SWEEP_RUN.items():
        args += ["--set", f"{key}={v}"]
    if checkpoint_s is not None:
        args += ["--checkpoint-s", str(checkpoint_s)]
    return [sys.executable, "-c", f"import sys; sys.path.insert(0, {PKG!r}); "
            "from healdem.__main__ import main; sys.exit(main(sys.argv[1:]))", *args]


@pytest.fixture(scope="module")
def whole_sweep(whole_tablet, tmp_path_factory):
    out = tmp_path_factory.mktemp("whole_sweep") / "S"
    r = subprocess.run(sweep_cli(out, whole_tablet), capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return out


# (event, seeded extra delay [s]): once a run has a checkpoint, once one has finished
SWEEP_KILLS = [("checkpoint", round(float(RNG.uniform(0.0, 0.3)), 3)), ("result", round(float(RNG.uniform(0.0, 0.3)), 3))]


@pytest.mark.parametrize("event, delay", SWEEP_KILLS, ids=[e for e, _ in SWEEP_KILLS])
def test_a_sweep_killed_at_any_moment_resumes_to_the_same_table(whole_tablet, whole_sweep, tmp_path, event, delay):
    out = tmp_path / "S"
    p = subprocess.Popen(sweep_cli(out, whole_tablet, checkpoint_s=0), stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL, start_new_session=True)
    pattern = "runs/*/result.partial/checkpoint.hdem" if event == "checkpoint" else "runs/*/result/summary.json"
    deadline = time.time() + 120
    while not list(out.glob(pattern)):
        assert p.poll() is None and time.time() < deadline, "the sweep ended before its kill point"
        time.sleep(0.01)
    time.sleep(delay)
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    done = {f: f.stat().st_mtime_ns for f in out.glob("runs/*/result/summary.json")}
    kept = {}
    for ck in out.glob("runs/*/result.partial/checkpoint.hdem"):
        info = json.loads((ck.parent / "progress.json").read_text())
        kept[ck.parent.parent.name] = healdem.Scene.load(str(ck)).step - info["ref"]["step0"]
    assert len(done) < 4
    r = subprocess.run(sweep_cli(out, whole_tablet), capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert all(f.stat().st_mtime_ns == t for f, t in done.items())      # what was done is not redone
    for run, step in kept.items():                                       # the others went on from their state
        assert f"resumed at step {step}," in (out / "runs" / run / "result" / "log.txt").read_text()
    cols = ["healing", "alpha", "sigma_max_over_sigma0", "strain_at_peak", "elastic_slope", "healing_events", "steps",
            "status", "folder"]
    assert healdem.load_sweep(out)[cols].equals(healdem.load_sweep(whole_sweep)[cols])
    for f in whole_sweep.glob("runs/*/result/series.csv"):
        assert (out / f.relative_to(whole_sweep)).read_bytes() == f.read_bytes()
