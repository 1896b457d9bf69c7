"""State files across format changes: a file written before the field tables (format 1,
parameters stored positionally) loads with every parameter it was written with, and in format 2
parameters are stored by name, so a file that lacks a field (written before the field existed)
loads with that field's default, and one naming a field this healdem does not know is refused."""
import pathlib
import struct

import numpy as np
import pytest

import healdem
from scenes import with_checksum

DATA = pathlib.Path(__file__).resolve().parents[1] / "data"
BEFORE = DATA / "state_before_field_tables.hdem"


def fields(data):
    """The (name, type, payload) fields of a state file's body: a second reader of the container
    (doc/state-format.md "Layout"), independent of the C++ one."""
    body_len = struct.unpack_from("<Q", data, 12)[0]
    at, end, out = 20, 20 + body_len, []
    while at < end:
        (n,) = struct.unpack_from("<H", data, at)
        name = data[at + 2:at + 2 + n].decode()
        kind, count = struct.unpack_from("<BQ", data, at + 2 + n)
        width = 1 if kind == 3 else 8
        start = at + 2 + n + 9
        out.append((name, kind, data[start:start + count * width]))
        at = start + count * width
    return out


def assemble(version, items):
    body = b"".join(struct.pack("<H", len(n)) + n.encode() + struct.pack("<BQ", k, len(p) // (1 if k == 3 else 8)) + p
                    for n, k, p in items)
    return with_checksum(b"HEALDEM\n" + struct.pack("<IQ", version, len(body)) + body + b"\0" * 8)


def test_a_format_1_file_loads_with_the_parameters_it_was_written_with():
    s = healdem.Scene.load(str(BEFORE))
    # The values tests/data/make_state_before_field_tables.py set.
    m = s.materials[0]
    assert (m.density, m.k1, m.k2, m.kc, m.kt, m.mu, m.gamma_n, m.gamma_t, m.phi_f) == (
        2.2, 2.0, 4.5, 0.7, 0.8, 0.4, 4e-5, 2e-5, 0.06)
    assert repr(s.materials[1]) == repr(healdem.HealMat(kc=0.0, mu=0.0))
    assert s.n == 27 and s.step == 600 and s.dt == 4e-6
    assert {w.name: w.mode for w in s.walls} == {"x-": healdem.WallMode.PRESSURE, "x+": healdem.WallMode.FIXED,
                                                 "y-": healdem.WallMode.PRESSURE, "y+": healdem.WallMode.PRESSURE,
                                                 "z-": healdem.WallMode.PRESSURE, "z+": healdem.WallMode.MOTION}
    assert all((w.mu, w.kc) == (0.3, 0.2) for w in s.walls)
    assert s.wall("x-").mass == 0.5 and s.wall("x-").pressure(0.005) == pytest.approx(0.025)
    z = s.wall("z+")
    assert z.motion.kind == healdem.ScheduleKind.TABLE and z.motion(1.0) == pytest.approx(0.0294 - 0.001)
    collider, loop, damping, recorder = s.engines[1], s.engines[2], s.engines[3], s.engines[6]
    assert (collider.skin, collider.rebuild_every) == (0.0011, 7)
    assert (loop.adopt_overlaps, loop.general_kernel, loop.wall_geometry) == (True, False, True)
    assert (damping.gamma_b, damping.gamma_br) == (3e-4, 6e-5)
    assert recorder.interval == 50 and len(recorder.table()["t"]) == 12


def test_a_format_1_file_goes_on_as_its_format_2_copy(tmp_path):
    old = healdem.Scene.load(str(BEFORE))
    old.save(str(tmp_path / "v2.hdem"))
    assert struct.unpack_from("<I", (tmp_path / "v2.hdem").read_bytes(), 8)[0] == healdem.STATE_FORMAT_VERSION == 2
    new = healdem.Scene.load(str(tmp_path / "v2.hdem"))
    for s in (old, new):
        s.log = None
        s.run(300)
    for a in ("pos", "vel", "angvel", "force"):
        assert np.array_equal(getattr(old, a), getattr(new, a)), a
    assert old.n_contacts == new.n_contacts > 0


def test_fields_are_read_by_name(tmp_path):
    s = healdem.Scene.load(str(BEFORE))
    s.save(str(tmp_path / "s.hdem"))
    items = fields((tmp_path / "s.hdem").read_bytes())
    names = [n for n, _, _ in items]
    # A file written before Collider.rebuild_every existed: the field and one count less.
    at = names.index("collider.rebuild_every")
    count = names.index("collider.fields")
    older = list(items)
    older[count] = ("collider.fields", 2, struct.pack("<q", struct.unpack("<q", items[count][2])[0] - 1))
    del older[at]
    (tmp_path / "older.hdem").write_bytes(assemble(2, older))
    back = healdem.Scene.load(str(tmp_path / "older.hdem"))
    assert back.engines[1].rebuild_every == healdem.Collider().rebuild_every == 0
    assert back.engines[1].skin == 0.0011
    # Fields in another order load alike.
    swapped = list(items)
    k = names.index("material.density")
    swapped[k], swapped[k + 1] = swapped[k + 1], swapped[k]
    (tmp_path / "swapped.hdem").write_bytes(assemble(2, swapped))
    assert repr(healdem.Scene.load(str(tmp_path / "swapped.hdem")).materials[0]) == repr(s.materials[0])
    # A field this healdem does not know (a newer file) is refused, naming it.
    newer = list(items)
    newer[names.index("material.phi_f")] = ("material.phi_g", 1, struct.pack("<d", 0.1))
    (tmp_path / "newer.hdem").write_bytes(assemble(2, newer))
    with pytest.raises(RuntimeError, match=r"unknown field 'material.phi_g' \(a file of a newer healdem\?\)"):
        healdem.Scene.load(str(tmp_path / "newer.hdem"))
