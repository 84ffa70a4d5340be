"""Parameter files and overrides: validated at load, every error names the key and the allowed range."""

import pytest

from freefall_common.flight import FlightCondition, FlightConditionError
from freefall_sim.model import ParameterError, load_nominal, load_parameters
from freefall_sim.model.params import parse_assignment

pytestmark = pytest.mark.unit


def test_every_nominal_parameter_has_unit_range_and_source():
    for key, param in load_nominal().items():
        assert param.source.startswith(("[SRC]", "[EST]", "[CAL]")) or "label" in param.source, key
        if isinstance(param.value, float):
            assert param.unit and param.minimum <= param.value <= param.maximum, key


def test_partial_file_overrides_only_its_keys(tmp_path):
    path = tmp_path / "cold.yaml"
    path.write_text(
        "fluid:\n  temperature: -20.0\nnose_gear:\n  restrictor_retract_diameter: {value: 2.8e-3, unit: m}\n"
    )
    params = load_parameters(path)
    assert params.number("fluid.temperature") == -20.0
    assert params.number("nose_gear.restrictor_retract_diameter") == 2.8e-3
    assert params.number("left_main_gear.mass") == load_nominal().number("left_main_gear.mass")
    assert params.fingerprint() != load_nominal().fingerprint()


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("fluid:\n  temperatur: 10\n", ["unknown parameter 'fluid.temperatur'", "fluid.temperature"]),
        ("fluid:\n  temperature: 90\n", ["fluid.temperature", "out of range", "[-40, 70] degC"]),
        ("fluid:\n  temperature: .nan\n", ["fluid.temperature", "[-40, 70] degC"]),
        ("fluid:\n  temperature: warm\n", ["fluid.temperature", "not a number"]),
        ("nose_gear:\n  mass: {value: 200, unit: lb}\n", ["nose_gear.mass", "'lb'", "'kg'"]),
        ("fluid:\n  name: water\n", ["fluid.name", "MIL-PRF-5606"]),
        ("fluid: [1, 2\n", ["bad.yaml"]),
    ],
)
def test_bad_parameter_file_is_refused_naming_the_key(tmp_path, text, words):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ParameterError) as err:
        load_parameters(path)
    for word in words:
        assert word in str(err.value)


def test_override_errors_name_their_origin():
    with pytest.raises(ParameterError, match=r"--set: nose_gear.restrictor_retract_diameter = 0.05 m is out of range"):
        load_parameters(None, {"nose_gear.restrictor_retract_diameter": "0.05"}, "--set")
    with pytest.raises(ParameterError, match="KEY=VALUE"):
        parse_assignment("fluid.temperature")


def test_physically_inconsistent_values_are_refused():
    from freefall_sim.model import FreefallSystem

    bad = load_nominal().with_values({"nose_gear.actuator_rod_diameter": 0.1}, "test")  # rod wider than bore
    with pytest.raises(ParameterError, match="nose_gear.actuator_rod_diameter"):
        FreefallSystem(bad, bad.nominal_flight())


@pytest.mark.parametrize(
    ("field", "value"),
    [("roll", 2.0), ("true_airspeed", float("inf")), ("normal_load_factor", float("nan")), ("pitch", True)],
)
def test_flight_condition_refuses_bad_fields_by_name(field, value):
    with pytest.raises(FlightConditionError, match=field):
        FlightCondition(**{field: value})


@pytest.mark.parametrize(("temperature", "centistokes"), [(-40.0, 354.0), (0.0, 38.0), (20.0, 19.0), (40.0, 11.0)])
def test_nominal_fluid_is_skydrol_ld4(temperature, centistokes):
    from freefall_sim.model import FreefallSystem

    params = load_parameters()
    assert params.value("fluid.name") == "Skydrol LD-4"
    fluid = FreefallSystem(params, params.nominal_flight()).fluid_model
    assert fluid.kinematic_viscosity(temperature) * 1e6 == pytest.approx(centistokes, rel=0.05)
