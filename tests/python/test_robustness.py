"""Bad input, damaged and foreign files, full and read-only disks, a second writer, and files from
elsewhere (doc/robustness.md, issue 23 parts 3 and 5): each refused with a message naming what is
wrong, leaving nothing half-written and losing nothing completed. Tiny scenes and tablets; the
cases other test files cover are listed in doc/robustness.md with their tests."""
import contextlib
import json
import math
import os
import pathlib
import re
import shutil
import struct
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

import healdem
from healdem import compression, parameters, tablet
from scenes import engines, lattice_in_box, with_checksum
from test_state_compat import assemble, fields

HERE = pathlib.Path(__file__).resolve().parent
PKG = os.path.dirname(os.path.dirname(healdem.__file__))
TINY = {"n": 27, "t_max1": 2.0, "t_max2": 2.0, "t0": 0.5, "tr1": 1.0, "tr2": 0.2, "tr3": 0.2}
RUN = dict(tau_cos=4.0, strain=0.02, record_every=200, progress=False)


def files(folder):
    """Every name under `folder`, hidden ones and those in subfolders included."""
    folder = pathlib.Path(folder)
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*")) if folder.exists() else []


def child(code, timeout=120, **kw):
    """Run `code` in a fresh Debian Python with this build's healdem and the tests' helpers."""
    head = f"import sys; sys.path[:0] = [{PKG!r}, {str(HERE)!r}]\n"
    return subprocess.run([sys.executable, "-c", head + textwrap.dedent(code)], capture_output=True, text=True,
                          timeout=timeout, **kw)


@pytest.fixture(scope="module")
def tiny_tablet(tmp_path_factory):
    out = tmp_path_factory.mktemp("tablet") / "t"
    tablet.prepare(out, progress=False, **TINY)
    return out


@pytest.fixture(scope="module")
def whole_run(tiny_tablet, tmp_path_factory):
    """An uninterrupted compression of the tiny tablet: what every other run must give."""
    out = tmp_path_factory.mktemp("whole") / "r"
    compression.compress(tiny_tablet, out, **RUN)
    return out


# ---- parameters: every field of every class, from the field tables ---------------------------

def _bad_values(f):
    """Values outside a field's registered range (its `valid` text), and non-finite ones."""
    valid, kind = f["valid"], f["type"]
    if kind == "bool":
        return [1]                                   # not True or False
    if kind == "int":
        if valid.startswith("an integer from"):
            lo, hi = (int(x) for x in re.findall(r"-?\d+", valid)[:2])
            return [lo - 1, hi + 1, 1.5]
        if valid.startswith("-1 or +1"):
            return [0, 2]
        lo = int(re.match(r">= (-?\d+)", valid).group(1))
        return [lo - 1, 2.5]
    out = [math.nan, math.inf, -math.inf]
    if m := re.match(r"(>=?) (-?[\d.]+)", valid):
        lo = float(m.group(2))
        out += [lo - 1.0] + ([lo] if m.group(1) == ">" else [])
    elif m := re.match(r"(-?[\d.]+) < \w+ < (-?[\d.]+)", valid):
        out += [float(m.group(1)), float(m.group(2))]
    return out


SETTABLE = [(cls, f) for cls in parameters.CLASSES if cls != "Schedule"
            for f in getattr(healdem._healdem, cls)._fields if f["access"] in ("parameter", "constructor")]


@pytest.mark.parametrize("cls, f", SETTABLE, ids=[f"{c}.{f['name']}" for c, f in SETTABLE])
def test_every_invalid_parameter_value_is_refused_naming_it(cls, f):
    """For each field a user sets, each value outside its registered range (and NaN, ±inf): the
    constructor and the property refuse it, naming the class, the field, the value and what would
    be valid; the object keeps its value."""
    make = getattr(healdem, cls)
    name = f["name"]
    for value in _bad_values(f):
        wrong_type = (f["type"] == "bool" and not isinstance(value, bool)) or \
                     (f["type"] == "int" and isinstance(value, float))
        error = TypeError if wrong_type else ValueError
        shown = f"{value:.6g}" if isinstance(value, float) else str(value)
        pattern = rf"{cls}.*\b{re.escape(name)} = {re.escape(shown)}( \S+)? is invalid: must be "
        with pytest.raises(error, match=pattern) as e:
            make(**{name: value})
        if not wrong_type and name != "k1":           # k1's rule names k2: "0 < k1 < k2"
            assert f["valid"].split(" (")[0] in str(e.value), str(e.value)
        if f["access"] == "parameter":
            o = make()
            before = getattr(o, name)
            with pytest.raises(error, match=pattern):
                setattr(o, name, value)
            assert getattr(o, name) == before or (isinstance(before, float) and math.isnan(before))


@pytest.mark.parametrize("factory, args, words", [
    ("constant", (math.nan,), "v0 = nan is invalid"),
    ("cosine", (0.0, math.inf, 1.0), "amplitude = inf is invalid"),
    ("cosine_ramp", (0.0, 1.0, 0.0, -1.0), "duration = -1 µs is invalid: must be > 0"),
    ("table", ([1.0, 0.0], [0.0, 1.0]), "times[1] = 0 µs is invalid: must be greater than times[0]"),
    ("table", ([0.0, 1.0], [0.0, math.nan]), "values[1] = nan is invalid"),
])
def test_schedules_refuse_what_they_cannot_follow(factory, args, words):
    with pytest.raises(ValueError, match=re.escape(words)):
        getattr(healdem.Schedule, factory)(*args)


def _float_fields(cls):
    import dataclasses

    return [f.name for f in dataclasses.fields(cls) if f.type in ("float", float)]


@pytest.mark.parametrize("cls, base", [(tablet.TabletParams, TINY), (compression.CompressionParams, {})],
                         ids=["TabletParams", "CompressionParams"])
def test_every_protocol_parameter_refuses_nan_and_infinities_naming_itself(cls, base):
    """Before: radius_mean = nan was reported as 'radius_min = 0.003 ... < radius_mean = nan',
    tr3 = nan as 'tr2 = 0.2 is invalid', and tr1, tr2 or tr3 = inf were accepted (an
    OverflowError traceback once the stage began)."""
    for name in _float_fields(cls):
        for value in (math.nan, math.inf, -math.inf):
            with pytest.raises(ValueError, match=rf"^{name} = {value!r} is invalid: must be "):
                cls(**{**base, name: value})


def test_a_radius_spread_the_cut_offs_cannot_keep_is_refused_not_drawn_forever(tmp_path):
    """Before: radius_std = inf (or 1e6) drew radii inside [radius_min, radius_max] forever."""
    out = tmp_path / "t"
    r = child(f"""
        from healdem import tablet
        for std in (float('inf'), 1e6, 10.0):
            try:
                tablet.prepare({str(out)!r}, progress=False, **{TINY!r}, radius_std=std)
            except ValueError as e:
                print(e)
    """, timeout=60)
    lines = r.stdout.splitlines()
    assert r.returncode == 0 and len(lines) == 3, r.stdout + r.stderr
    assert lines[0].startswith("radius_std = inf is invalid: must be a finite number")
    for line, std in zip(lines[1:], ("1000000.0", "10.0")):
        assert line.startswith(f"radius_std = {std} is invalid: must be small enough that N(radius_mean, radius_std)")
    assert not out.exists()


# ---- protocol settings -------------------------------------------------------------------------

def test_a_tablet_of_another_healdem_that_lacks_parameters_is_refused(tiny_tablet, tmp_path):
    """Before: a tablet whose params.json lacked k2 or p0_ratio (an older healdem's, or edited)
    loaded, and the compression died with KeyError: 'k2'."""
    copy = tmp_path / "t"
    shutil.copytree(tiny_tablet, copy)
    data = json.loads((copy / "params.json").read_text())
    del data["params"]["p0_ratio"]
    (copy / "params.json").write_text(json.dumps(data))
    with pytest.raises(ValueError, match=r"params.json lacks the preparation parameters p0_ratio: a tablet of "
                                         r"another healdem"):
        compression.compress(copy, tmp_path / "r", **RUN)
    assert not (tmp_path / "r").exists() and not list(tmp_path.glob(".r*"))


def test_a_tablet_whose_state_holds_another_n_is_refused(tiny_tablet, tmp_path):
    copy = tmp_path / "t"
    shutil.copytree(tiny_tablet, copy)
    data = json.loads((copy / "params.json").read_text())
    data["params"]["n"] = 64
    (copy / "params.json").write_text(json.dumps(data))
    with pytest.raises(ValueError, match=r"holds 27 particles but .*params.json says n = 64: the folder mixes two"):
        compression.compress(copy, tmp_path / "r", **RUN)


def test_a_sweep_grid_naming_an_unknown_parameter_is_refused_by_the_cli(tiny_tablet, tmp_path):
    r = child(f"""
        from healdem.__main__ import main
        sys.exit(main(["sweep", "--out", {str(tmp_path / 'S')!r}, "--tablet", {str(tiny_tablet)!r},
                       "--grid", "alpah=0.5,0.9"]))
    """)
    assert r.returncode == 2 and "'alpah' is not a parameter of a sweep" in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "S").exists()


# ---- state files: lying headers and counts, devices, pipes -----------------------------------

@pytest.fixture(scope="module")
def state_items(tmp_path_factory):
    s = lattice_in_box(2)
    s.engines = engines(recorder=healdem.Recorder(interval=1))
    s.log = None
    s.run(3)
    path = tmp_path_factory.mktemp("state") / "s.hdem"
    s.save(str(path))
    return fields(path.read_bytes())


@pytest.mark.parametrize("count", ["particles.count", "materials.count", "walls.count", "engines.count",
                                   "recorder.columns", "wall.fields", "collider.fields", "material.fields"])
@pytest.mark.parametrize("value", [10**15, 2**63 - 1, -1])
def test_a_lying_count_is_refused_before_anything_is_allocated(state_items, tmp_path, count, value):
    """A count of 1e15 particles (or materials, walls, engines, columns, fields) in a file whose
    checksum is right: refused, naming the file and what does not match, without allocating for
    the count (every array is sized by the bytes it has, each bounded by the file's size)."""
    items = list(state_items)
    at = [n for n, _, _ in items].index(count)
    items[at] = (count, 2, struct.pack("<q", value))
    path = tmp_path / "lying.hdem"
    path.write_bytes(assemble(2, items))
    with pytest.raises(RuntimeError, match=rf"state file {re.escape(str(path))} refused: "):
        healdem.Scene.load(str(path))


def test_a_lying_array_length_or_body_size_is_refused(state_items, tmp_path):
    data = bytearray(assemble(2, state_items))
    name = b"particles.pos"
    at = data.find(struct.pack("<H", len(name)) + name) + 2 + len(name) + 1
    path = tmp_path / "x.hdem"
    for n in (10**15, 2**64 - 1):
        data[at:at + 8] = struct.pack("<Q", n)
        path.write_bytes(with_checksum(data))
        with pytest.raises(RuntimeError, match=r"field 'particles.pos' is longer than the file"):
            healdem.Scene.load(str(path))
    whole = assemble(2, state_items)
    for body, announced in ((10**15, str(10**15 + 28)), (2**64 - 1, "more than 2\\^64")):
        path.write_bytes(whole[:12] + struct.pack("<Q", body) + whole[20:])
        with pytest.raises(RuntimeError, match=rf"truncated or padded: {len(whole)} bytes, the header announces "
                                               rf"{announced}$"):
            healdem.Scene.load(str(path))


def test_a_file_of_another_kind_is_refused_before_it_is_read_whole(tmp_path):
    """Before: a state file was read whole before its header was looked at: /dev/zero filled the
    memory (here: 13 s to a 3 GB limit, then 'bad magic'), a FIFO blocked the load forever."""
    fifo = tmp_path / "pipe.hdem"
    os.mkfifo(fifo)
    r = child(f"""
        import resource, healdem
        resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))   # a read of /dev/zero would fail
        for path in ("/dev/zero", {str(fifo)!r}):
            try:
                healdem.Scene.load(path)
            except RuntimeError as e:
                print(e)
    """, timeout=30)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert len(lines) == 2 and all("refused: not a regular file (a device, a pipe or a socket)" in x for x in lines)


def test_a_state_file_cut_at_any_length_is_refused(state_items, tmp_path):
    whole = assemble(2, state_items)
    path = tmp_path / "cut.hdem"
    for size in sorted({0, 7, 8, 19, 20, 27, 28, len(whole) // 3, len(whole) - 9, len(whole) - 1}):
        path.write_bytes(whole[:size])
        with pytest.raises(RuntimeError, match=r"refused: (not a healdem state file|truncated)"):
            healdem.Scene.load(str(path))


# ---- results folders and sweep tables ----------------------------------------------------------

@pytest.mark.parametrize("name, content, words", [
    ("summary.json", "[1, 2]", "holds a JSON list, not an object"),
    ("params.json", '"x"', "holds a JSON str, not an object"),
    ("summary.json", '{"sigma_max_over_sigma0": 1.', "is unreadable or corrupt"),
    ("series.csv", bytes(range(256)) * 4, "is unreadable or corrupt"),
    ("series.csv", "", "is unreadable or corrupt (it is empty)"),
    ("series.csv", "cut", "is unreadable or corrupt (it is cut short"),
    ("series.csv", "a,b\n1,2\n", "is not a table of healdem's: it has no column step, strain, stress"),
], ids=["summary-list", "params-str", "summary-cut", "series-binary", "series-empty", "series-cut", "series-foreign"])
def test_a_damaged_or_foreign_results_folder_is_named_and_kept(whole_run, tmp_path, name, content, words):
    """Before: a summary.json holding a list gave TypeError 'list indices must be integers', a
    binary series.csv a UnicodeDecodeError, an empty one pandas' EmptyDataError, a series cut
    mid-row loaded (its last row half NaN) and compress returned it as the run's result."""
    copy = tmp_path / "r"
    shutil.copytree(whole_run, copy)
    target = copy / name
    if content == "cut":
        content = target.read_text()[:-30]
    (target.write_bytes if isinstance(content, bytes) else target.write_text)(content)
    before = {p.name: p.read_bytes() for p in copy.iterdir()}
    with pytest.raises(ValueError, match=re.escape(str(target)) + ".*" + re.escape(words)):
        healdem.load_results(copy)
    assert {p.name: p.read_bytes() for p in copy.iterdir()} == before     # nothing removed or rewritten


def test_a_damaged_sweep_table_is_named(tmp_path):
    for content, words in ((b"\x80\x81\x82\n", "is unreadable or corrupt"), (b"", "it is empty"),
                           (b"alpha,status,folder\n0.5,done,runs/a", "it is cut short"),
                           (b"x,y\n1,2\n", "has no column status, folder")):
        (tmp_path / "sweep.csv").write_bytes(content)
        with pytest.raises(ValueError, match=re.escape(str(tmp_path / "sweep.csv")) + ".*" + re.escape(words)):
            healdem.load_sweep(tmp_path)



def test_an_unreadable_table_given_to_the_sweep_command_is_named(tmp_path, capsys):
    from healdem.__main__ import main

    bad = tmp_path / "rows.csv"
    bad.write_bytes(b"\x80\x81\x82\n")
    assert main(["sweep", "--out", str(tmp_path / "S"), "--prepare", "n=8", "--table", str(bad)]) == 2
    err = capsys.readouterr().err
    assert f"--table {bad} is unreadable" in err and "Traceback" not in err


# ---- folders and disks -------------------------------------------------------------------------

@pytest.fixture
def mount(tmp_path):
    """mount(options) -> a fresh tmpfs folder (root only; skipped otherwise); unmounted after."""
    made = []

    def make(options):
        where = tmp_path / f"mnt{len(made)}"
        where.mkdir()
        r = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(where)], capture_output=True)
        if r.returncode != 0:
            pytest.skip(f"cannot mount a tmpfs here (needs root): {r.stderr.decode().strip()}")
        made.append(where)
        return where

    yield make
    for where in made:
        subprocess.run(["umount", "-l", str(where)], check=False)


def test_a_read_only_output_folder_is_refused_in_one_line(tiny_tablet, mount):
    """Writable by nobody, root included (the test of a locked folder skips for root)."""
    ro = mount("ro,size=1m")
    r = child(f"""
        from healdem.__main__ import main
        sys.exit(main(["compress", "--tablet", {str(tiny_tablet)!r}, "--out", {str(ro / 'r')!r}]))
    """)
    assert r.returncode == 2 and "is not writable" in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_a_full_disk_fails_the_write_and_a_rerun_with_space_completes_it(tiny_tablet, whole_run, mount):
    """A compression writing onto a nearly full tmpfs: the write that finds no space fails with
    the system's 'No space left on device', nothing half-written is left (no temporary, no
    results folder, the partial folder's state whole), and once there is space again the same
    call resumes and gives the uninterrupted run's series, byte for byte."""
    disk = mount("size=256k")
    filler = disk / "filler"
    free = 64 * 1024
    filler.write_bytes(b"\0" * (os.statvfs(disk).f_bavail * os.statvfs(disk).f_frsize - free))
    out = disk / "r"
    with pytest.raises((OSError, RuntimeError), match="No space left on device"):
        compression.compress(tiny_tablet, out, checkpoint_s=0, **RUN)
    left = [n for n in files(disk) if n != "filler"]
    assert not out.exists() and not [n for n in left if ".tmp" in n], left
    if (disk / "r.partial" / "checkpoint.hdem").exists():
        healdem.Scene.load(str(disk / "r.partial" / "checkpoint.hdem"))     # whole
        json.loads((disk / "r.partial" / "progress.json").read_text())
    filler.unlink()
    compression.compress(tiny_tablet, out, checkpoint_s=0, **RUN)
    assert (out / "series.csv").read_bytes() == (whole_run / "series.csv").read_bytes()
    assert files(disk) == files(out.parent) and not (disk / "r.partial").exists()


# ---- a second writer at once -------------------------------------------------------------------

HOLD = """
    import os, pathlib, time
    from healdem import compression, tablet
    gate = pathlib.Path({gate!r})
    real = compression.record
    calls = [0]
    def record(s, ref):                      # hold the run at its 3rd record until the gate opens
        calls[0] += 1
        if calls[0] == 3:
            gate.with_suffix(".held").write_text("")
            while not gate.exists():
                time.sleep(0.02)
        return real(s, ref)
    compression.record = record
"""


def _wait_for(path, p, timeout=60):
    deadline = time.time() + timeout
    while not path.exists():
        assert p.poll() is None and time.time() < deadline, p.communicate()
        time.sleep(0.02)


@contextlib.contextmanager
def held_child(code, gate):
    """A Python child running `code` (which holds itself at a gate: writes <gate>.held, then waits
    for <gate>): yields the process once it is held; leaving opens the gate, and the child must
    then end cleanly."""
    p = subprocess.Popen([sys.executable, "-c", f"import sys; sys.path[:0] = [{PKG!r}]\n" + textwrap.dedent(code)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _wait_for(gate.with_suffix(".held"), p)
        yield p
        gate.write_text("")
        assert p.wait(timeout=120) == 0, p.communicate()
    finally:
        if p.poll() is None:
            p.kill()


def test_a_second_compression_into_the_same_folder_is_refused_at_once(tiny_tablet, whole_run, tmp_path):
    """Before: two compressions into one `out` shared its partial folder; one with other
    parameters replaced the other's finished results, one removing the partial folder broke the
    other's next checkpoint."""
    out, gate = tmp_path / "r", tmp_path / "gate"
    code = HOLD.format(gate=str(gate)) + f"""
    compression.compress({str(tiny_tablet)!r}, {str(out)!r}, checkpoint_s=0, **{RUN!r})
    """
    with held_child(code, gate) as p:
        for kw in (RUN, {**RUN, "strain": 0.01}):          # the same run, and one with other parameters
            with pytest.raises(ValueError, match=rf"results folder {re.escape(str(out))} is being written by another "
                                                 rf"process \(pid {p.pid}\)"):
                compression.compress(tiny_tablet, out, **kw)
        assert not out.exists()
    assert (out / "series.csv").read_bytes() == (whole_run / "series.csv").read_bytes()
    assert sorted(x.name for x in tmp_path.iterdir()) == ["gate", "gate.held", "r"]   # no lock, no partial left
    series, _ = compression.compress(tiny_tablet, out, **RUN)           # and the next call gets the result
    assert (series["step"] > 0).all()


def test_a_second_preparation_of_the_same_folder_is_refused_at_once(tiny_tablet, tmp_path):
    out, gate = tmp_path / "t", tmp_path / "gate"
    code = f"""
    import pathlib, time
    from healdem import measure, tablet
    gate = pathlib.Path({str(gate)!r})
    real, calls = measure.kinetic_energy, [0]
    def kinetic_energy(s):                   # hold the preparation at its 3rd check
        calls[0] += 1
        if calls[0] == 3:
            gate.with_suffix(".held").write_text("")
            while not gate.exists():
                time.sleep(0.02)
        return real(s)
    measure.kinetic_energy = kinetic_energy
    tablet.prepare({str(out)!r}, progress=False, **{TINY!r})
    """
    with held_child(code, gate) as p:
        with pytest.raises(ValueError, match=rf"tablet folder {re.escape(str(out))} is being written by another "
                                             rf"process \(pid {p.pid}\)"):
            tablet.prepare(out, progress=False, **TINY)
    assert (out / "tablet.hdem").read_bytes() == (tiny_tablet / "tablet.hdem").read_bytes()
    assert not list(tmp_path.glob(".t.lock"))


# ---- untrusted files: nothing they hold is ever run ------------------------------------------

def test_no_loader_uses_pickle_eval_or_exec():
    """The package's sources: no pickle, marshal, shelve, yaml, eval or exec, and numpy arrays
    never loaded with allow_pickle. One literal_eval reads the defaults of the C++ field tables
    (never a file)."""
    pkg = pathlib.Path(healdem.__file__).parent
    banned = re.compile(r"\b(pickle|cPickle|marshal|shelve|yaml|dill|cloudpickle|read_pickle|allow_pickle)\b|"
                        r"(?<![\w.])(eval|exec)\s*\(|np\.load\s*\(")
    hits = []
    for src in sorted(pkg.glob("*.py")):
        for k, line in enumerate(src.read_text().splitlines(), 1):
            code = line.split("#")[0]
            if banned.search(code):
                hits.append(f"{src.name}:{k}: {line.strip()}")
    assert not hits, hits
    assert "literal_eval" in (pkg / "parameters.py").read_text()


def test_loading_files_that_carry_code_runs_none_of_it(whole_run, tmp_path):
    """State files, results folders, tablets and sweep tables holding Python source and a pickle
    that would create a file when unpickled: they load as data (or are refused), the file is
    never made, and no code is compiled or executed while they load (Python's audit events)."""
    import pickle

    marker = tmp_path / "pwned"

    class Payload:
        def __reduce__(self):
            return (open, (str(marker), "w"))

    blob = pickle.dumps(Payload())
    source = f"__import__('pathlib').Path({str(marker)!r}).write_text('x')"
    results = tmp_path / "r"
    shutil.copytree(whole_run, results)
    summary = json.loads((results / "summary.json").read_text())
    summary["version"] = source
    summary["notes"] = blob.hex()
    (results / "summary.json").write_text(json.dumps(summary))
    with open(results / "series.csv", "a") as f:
        f.write(",".join([source.replace(",", ";")] * len(open(results / "series.csv").readline().split(","))) + "\n")
    sweep_dir = tmp_path / "S"
    sweep_dir.mkdir()
    (sweep_dir / "sweep.csv").write_text(f"alpha,status,folder\n\"{source}\",done,runs/x\n")
    state = tmp_path / "s.hdem"
    s = lattice_in_box(2)
    s.engines = engines()
    s.save(str(state))
    data = bytearray(state.read_bytes())
    version = data.find(healdem.__version__.encode())
    items = fields(bytes(data))
    items[0] = ("healdem.version", 3, blob)                 # a pickle where the version string goes
    (tmp_path / "pickled.hdem").write_bytes(assemble(2, items))
    (tmp_path / "raw.hdem").write_bytes(blob)               # a pickle given as a state file
    assert version > 0
    r = child(f"""
        import sys, healdem
        events = []
        def hook(event, args):
            if event in ("exec", "compile", "pickle.find_class", "os.system", "subprocess.Popen", "os.exec",
                         "builtins.input", "ctypes.dlopen", "import") and armed[0]:
                events.append((event, str(args)[:80]))
        armed = [False]
        def loads():
            out = []
            for path in ({str(state)!r}, {str(tmp_path / 'pickled.hdem')!r}, {str(tmp_path / 'raw.hdem')!r}):
                try:
                    out.append(healdem.Scene.load(path).n)
                except RuntimeError as e:
                    out.append(str(e).split(": ", 1)[1][:40])
            series, summary = healdem.load_results({str(results)!r})
            out.append(summary["version"][:10])
            out.append(str(healdem.load_sweep({str(sweep_dir)!r})["alpha"][0])[:10])
            return out
        loads()                                   # imports and caches warmed up
        sys.addaudithook(hook)
        armed[0] = True
        print(loads())
        armed[0] = False
        print("EVENTS", events)
    """)
    assert r.returncode == 0, r.stderr
    assert "EVENTS []" in r.stdout, r.stdout
    assert not marker.exists()
    assert "8," in r.stdout and "not a healdem state file" in r.stdout and "__import__" in r.stdout


def test_the_dask_docs_say_a_cluster_must_be_trusted_or_use_tls():
    text = (pathlib.Path(__file__).resolve().parents[2] / "doc" / "sweeps.md").read_text()
    section = text[text.index("**Security**"):]
    for words in ("trusted network", "tls://", "--tls-ca-file", "require_encryption=True",
                  "DASK_DISTRIBUTED__COMM__TLS__CA_FILE"):
        assert words in section, words


def test_every_test_doc_robustness_names_exists():
    """doc/robustness.md's table names its tests as `file::test` (or `::test` for the file of the
    row before); each must be a test of that file."""
    doc = (pathlib.Path(__file__).resolve().parents[2] / "doc" / "robustness.md").read_text()
    missing, current = [], None
    for module, name in re.findall(r"`(test_\w+)?(?:::(test_\w+))?`", doc):
        if not module and not name:
            continue
        current = module or current
        source = (HERE / f"{current}.py").read_text()
        if name and f"def {name}(" not in source:
            missing.append(f"{current}::{name}")
    assert not missing, missing


def test_a_folder_holding_only_the_temporary_of_a_killed_first_write_is_taken_up(tiny_tablet, whole_run, tmp_path):
    """A kill during the very first write into a new partial folder (progress.json's temporary,
    not yet renamed) leaves a folder with just that temporary: the rerun starts it afresh (it was
    refused as someone else's folder, found by the sweep kill test)."""
    out = tmp_path / "r"
    partial = tmp_path / "r.partial"
    partial.mkdir()
    (partial / ".progress.json.ebhaylij.tmp.json").write_bytes(b"")
    compression.compress(tiny_tablet, out, **RUN)
    assert (out / "series.csv").read_bytes() == (whole_run / "series.csv").read_bytes() and not partial.exists()
    # A user's file is still never taken for healdem's debris.
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / ".notes.tmp").write_text("x")
    with pytest.raises(ValueError, match="not empty"):
        compression.compress(tiny_tablet, mine, **RUN)


def test_a_dt_above_the_tablet_s_network_bound_is_refused_though_below_the_one_contact_bound(tiny_tablet, tmp_path):
    """Between the network's bound and the one-contact dt_stable a packing runs without an error
    and never settles (doc/stability.md): every run refuses such a dt up front (the compression's
    before it writes anything)."""
    s, params = tablet.load_tablet(tiny_tablet)
    compression.setup(s, compression.CompressionParams(), params)
    net = healdem.measure.network_time_step(s)
    assert net["ratio"] < 1
    dt = 0.5 * (net["dt_network"] + net["dt_stable"])
    with pytest.raises(ValueError, match="above the stability bound of the contact network at step"):
        compression.compress(tiny_tablet, tmp_path / "r", **{**RUN, "dt": dt})
    assert not (tmp_path / "r").exists() and not (tmp_path / "r.partial").exists()


def test_a_kill_after_the_last_record_s_checkpoint_resumes_to_the_uninterrupted_end(tiny_tablet, whole_run, tmp_path):
    """Checkpointed at its last record (ε reached), killed before the run was marked finished: the
    rerun ends there, with the uninterrupted run's rows, not one record further (found by the
    sweep kill test on CI's clean clone: 22200 steps against 22000)."""
    out = tmp_path / "r"
    r = child(f"""
        import os
        from healdem import compression
        run = compression._run
        def killed_after(*a, **kw):
            run(*a, **kw)
            os._exit(9)  # as a kill -9 between the last record's checkpoint and the 'finished' one
        compression._run = killed_after
        compression.compress({str(tiny_tablet)!r}, {str(out)!r}, checkpoint_s=0, **{RUN!r})
    """)
    assert r.returncode == 9, r.stderr
    assert (tmp_path / "r.partial" / "checkpoint.hdem").exists() and not out.exists()
    compression.compress(tiny_tablet, out, **RUN)
    assert (out / "series.csv").read_bytes() == (whole_run / "series.csv").read_bytes()
