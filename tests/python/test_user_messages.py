"""What a user reads and the small refusals: values in messages with units and six significant
digits, a warning for a coarse dt, engine parameters checked when built, reprs, docstrings with
units, refused calls that would do nothing useful, no stale temporaries, integer columns."""
import inspect
import os
import subprocess
import sys

import numpy as np
import pytest

import healdem
from scenes import engines, lattice_in_box, two_spheres


def test_coincident_centres_are_refused_even_when_overlaps_are_adopted():
    s = two_spheres(0.0, adopt=True)
    with pytest.raises(ValueError, match=r"particles 0 and 1 have coincident centres \(distance 0\)"):
        s.run(1)


def test_a_dt_far_above_the_recommended_one_warns():
    s = two_spheres(0.0099)
    info = s.time_step()
    s.dt = 6 * info["dt_recommended"]
    assert s.dt < info["dt_stable"]
    s.run(1)
    assert any(m.startswith("WARNING: dt = ") and "times the recommended" in m for m in s.messages), s.messages
    s.dt = 4 * info["dt_recommended"]
    s.run(1)
    assert not any("WARNING" in m for m in s.messages)


@pytest.mark.parametrize("make, message", [
    (lambda: healdem.Collider(skin=-1.0), r"Collider.skin = -1 mm is invalid: must be >= 0 \(0: 0.2 x the mean radius"),
    (lambda: healdem.Collider(rebuild_every=-2), r"Collider.rebuild_every = -2 is invalid: must be >= 0 \(0: rebuild only"),
    (lambda: healdem.Recorder(interval=0), r"Recorder.interval = 0 is invalid: must be >= 1"),
    (lambda: setattr(healdem.Collider(), "skin", float("nan")), r"Collider.skin = nan mm is invalid"),
    (lambda: setattr(healdem.Recorder(), "interval", -5), r"Recorder.interval = -5 is invalid"),
])
def test_engine_parameters_are_checked_when_set(make, message):
    with pytest.raises(ValueError, match=message):
        make()


def test_messages_give_six_significant_digits_and_units():
    s = healdem.Scene()
    with pytest.raises(ValueError, match=r"^dt = -0.00123457 µs is invalid: must be > 0 \(or 0: the recommended"):
        s.dt = -0.0012345678912345
    with pytest.raises(ValueError, match=r"^HealMat\.kc = -1.23457 mg/µs² is invalid: must be >= 0$"):
        healdem.HealMat(kc=-1.2345678912345)


def test_scene_repr_says_what_it_holds():
    s = lattice_in_box(2)
    s.engines = engines()
    s.log = None
    s.dt = 5e-6
    s.run(3)
    r = repr(s)
    for part in ("n=8", "contacts=0", "walls=6 (box 0.024 x 0.024 x 0.024 mm)", "time=1.5e-05 µs", "step=3",
                 "dt=5e-06 µs", "threads=1"):
        assert part in r, r
    p = healdem.Scene()
    p.set_periodic([0.1, 0.2, 0.3])
    assert "periodic cell 0.1 x 0.2 x 0.3 mm" in repr(p) and "n=0" in repr(p)


# Properties with a physical dimension: their docstrings give the unit in brackets.
DIMENSIONAL = {
    "Scene": ["dt", "time", "pos", "vel", "angvel", "force", "torque", "radius", "mass", "kc", "cell_size",
              "contact_delta_max", "contact_xi"],
    "Wall": ["position", "velocity", "kc", "load", "area", "load_position", "mass", "pressure", "motion"],
    "HealMat": ["density", "k1", "k2", "kc", "kt", "gamma_n", "gamma_t"],
    "HealPhys": ["k1", "k2", "kt", "gamma_n", "gamma_t", "delta_f", "delta_star"],
    "Collider": ["skin"],
    "BackgroundDamping": ["gamma_b", "gamma_br"],
}


def test_every_property_has_a_docstring_and_dimensional_ones_their_unit():
    missing = []
    for name in dir(healdem):
        cls = getattr(healdem, name)
        if not inspect.isclass(cls) or hasattr(cls, "__members__"):  # enums: pybind11's own properties
            continue
        for attr, value in vars(cls).items():
            if isinstance(value, property) and not attr.startswith("_") and not (value.__doc__ or "").strip():
                missing.append(f"{name}.{attr}")
    assert not missing, f"properties without a docstring: {missing}"
    for cls, attrs in DIMENSIONAL.items():
        for attr in attrs:
            doc = getattr(healdem, cls).__dict__[attr].__doc__
            assert "[" in doc and "]" in doc, f"{cls}.{attr}: no unit in {doc!r}"
    for attr in ("threads", "step", "n", "n_contacts"):
        assert "[-]" in healdem.Scene.__dict__[attr].__doc__, attr


def test_until_must_be_callable_and_is_refused_before_any_step():
    s = two_spheres(0.02)
    with pytest.raises(TypeError, match=r"until = True is invalid: must be a callable"):
        s.run(until=True)
    assert s.step == 0


def test_loading_a_directory_says_it_is_one(tmp_path):
    with pytest.raises(RuntimeError, match=r"is a directory, not a state file"):
        healdem.Scene.load(str(tmp_path))


def test_a_save_cleans_temporaries_left_by_a_killed_save(tmp_path):
    """A save killed mid-write leaves `<target>.tmp.<pid>`; the next save of that target removes
    those whose process is gone and that are older than 10 minutes (a live process's temporary,
    or a fresh one of a process on another host, is its own business)."""
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    target = tmp_path / "state.hdem"
    stale = tmp_path / f"state.hdem.tmp.{dead.pid}"
    alive = tmp_path / f"state.hdem.tmp.{os.getppid()}"
    other = tmp_path / f"other.hdem.tmp.{dead.pid}"
    fresh = tmp_path / f"state.hdem.tmp.{dead.pid + 1 if dead.pid + 1 != os.getpid() else dead.pid + 2}"
    for f in (stale, alive, other, fresh):
        f.write_bytes(b"half a state")
    hour_ago = os.path.getmtime(stale) - 3600
    for f in (stale, alive, other):
        os.utime(f, (hour_ago, hour_ago))
    two_spheres(0.02).save(str(target))
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([target.name, alive.name, other.name, fresh.name])
    assert healdem.Scene.load(str(target)).n == 2


def test_recorder_counts_are_integers():
    s = lattice_in_box(2)
    rec = healdem.Recorder(interval=2)
    s.engines = engines(recorder=rec)
    s.log = None
    s.run(6)
    t = rec.table()
    for col in ("step", "contacts", "x-_contacts", "z+_contacts"):
        assert t[col].dtype == np.int64, col
    assert t["t"].dtype == np.float64 and list(t["step"]) == [0, 2, 4]
    assert rec.frame()["step"].dtype == np.int64
