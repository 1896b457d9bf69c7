"""One registration per parameter (pkg/core/Fields.hpp): the Python face every field table gives
its class — keyword and positional construction, type and range checks that name the parameter
and keep the old value, an evaluable repr, and the units in the docstrings."""
import math

import pytest

import healdem

EVERY = [healdem.HealMat, healdem.Wall, healdem.Collider, healdem.BackgroundDamping, healdem.Recorder]


@pytest.mark.parametrize("cls", EVERY)
def test_repr_builds_the_same_object(cls):
    o = cls()
    assert repr(eval(repr(o), vars(healdem))) == repr(o)
    assert repr(o).startswith(cls.__name__ + "(")


def test_keywords_positions_and_unknown_names():
    assert healdem.Recorder(25).interval == 25
    assert healdem.Wall(0, 1, 0.5).name == "x+" and healdem.Wall(0, 1, 0.5).position == 0.5
    with pytest.raises(TypeError, match=r"Collider\(\) got an unknown parameter 'skn'; valid: skin, rebuild_every"):
        healdem.Collider(skn=0.1)
    with pytest.raises(TypeError, match=r"Recorder\(\) got interval twice"):
        healdem.Recorder(10, interval=20)
    with pytest.raises(TypeError, match=r"takes at most 2 positional arguments \(interval, energy\), 3 given"):
        healdem.Recorder(10, False, 20)


def test_types_are_checked():
    with pytest.raises(TypeError, match=r"Recorder.interval = 2.5 is invalid: must be an integer"):
        healdem.Recorder(interval=2.5)
    with pytest.raises(TypeError, match=r"HealMat.kc = 'soft' is invalid: must be a number"):
        healdem.HealMat(kc="soft")
    with pytest.raises(TypeError, match=r"InteractionLoop.adopt_overlaps = 1 is invalid: must be True or False"):
        healdem.InteractionLoop(adopt_overlaps=1)


def test_a_refused_value_leaves_the_object_as_it_was():
    m = healdem.HealMat(k2=6.0)
    with pytest.raises(ValueError, match=r"HealMat.k1 = 7 mg/µs² is invalid: must be 0 < k1 < k2"):
        m.k1 = 7.0
    assert m.k1 == 2.5
    d = healdem.BackgroundDamping()
    with pytest.raises(ValueError, match=r"BackgroundDamping.gamma_b = -1 mg/µs is invalid: must be >= 0"):
        d.gamma_b = -1.0
    assert d.gamma_b == 2e-4
    w = healdem.Wall()
    with pytest.raises(ValueError, match=r"Wall z- mu = nan is invalid: must be >= 0"):
        w.mu = math.nan
    assert w.mu == 0.0
    with pytest.raises(ValueError, match=r"Wall.axis = 3 is invalid: must be an integer from 0 to 2"):
        healdem.Wall(axis=3)
    with pytest.raises(AttributeError):
        w.axis = 1  # set at construction only


def test_keyword_construction_validates_all_together():
    m = healdem.HealMat(k1=6.0, k2=8.0)  # k1 > the default k2, fine with the new k2
    assert (m.k1, m.k2) == (6.0, 8.0)


def test_docstrings_carry_unit_range_and_type():
    doc = healdem.Collider.skin.__doc__
    assert "[mm]" in doc and ">= 0 (0: 0.2 x the mean radius" in doc and "(float)" in doc
    assert "[steps]" in healdem.Recorder.interval.__doc__


def test_the_protocol_s_parameters_are_the_field_tables_own():
    """TabletParams and CompressionParams take every material and engine parameter from the
    field tables (one registration): each HealMat field the stages do not set, each
    BackgroundDamping field and each HealingEngine field but `preemptive` is a field of the
    same name with the table's default, so a field added in C++ cannot silently keep its C++
    default in tablets and compressions."""
    import dataclasses

    from healdem import compression, parameters, tablet

    def defaults(cls):
        return {f.name: f.default for f in dataclasses.fields(cls)}

    tab, com = defaults(tablet.TabletParams), defaults(compression.CompressionParams)
    for cls, params, skip in (("HealMat", tab, tablet.SET_BY_STAGES), ("BackgroundDamping", tab, ()),
                              ("HealingEngine", com, ("preemptive",))):
        for name in parameters.names(cls):
            if name in skip:
                continue
            assert name in params, f"{cls}.{name} is not a parameter of the protocol"
            assert params[name] == parameters.field(cls, name)["value"], f"{cls}.{name}"
    mat = tablet.TabletParams(phi_f=0.07, k1=2.0).material(mu=0.3)
    assert (mat.phi_f, mat.k1, mat.mu, mat.kc) == (0.07, 2.0, 0.3, 0.0)


def test_a_healmat_field_without_a_yade_mapping_fails_loudly(monkeypatch):
    """material_from_yade names every HealMat field; one added in C++ without a YADE mapping is an
    error naming it, not a silent C++ default in every import."""
    from healdem import parameters, yade

    table = parameters.names("HealMat")
    mapped = {n: parameters.field("HealMat", n)["value"] for n in table}
    assert yade._healmat("LudingMat", **mapped).k2 == mapped["k2"]
    monkeypatch.setattr(parameters, "names", lambda cls: table + ("cohesion_length",) if cls == "HealMat" else ())
    with pytest.raises(NotImplementedError, match="cohesion_length"):
        yade._healmat("LudingMat", **mapped)


def test_the_unit_factors_are_the_exact_powers_of_ten_of_their_dimensions():
    """mm, mg, µs against SI: each factor is its dimension's product of the base factors (to a
    rounding), held as the literal power of ten, so that round SI values convert to round ones."""
    from healdem import units

    L, M, T = units.LENGTH, units.MASS, units.TIME
    dims = {"velocity": L / T, "angular_velocity": 1 / T, "acceleration": L / T**2, "density": M / L**3,
            "force": M * L / T**2, "torque": M * L**2 / T**2, "energy": M * L**2 / T**2, "stiffness": M / T**2,
            "viscosity": M / T, "stress": M / (L * T**2)}
    for name, product in dims.items():
        factor = units.FACTORS[name]
        assert abs(factor - product) <= 4e-16 * factor and factor == float(f"{factor:.0e}"), name
    assert units.from_si(2.5e6, "stiffness") == 2.5 and units.from_si(2000.0, "density") == 2.0
