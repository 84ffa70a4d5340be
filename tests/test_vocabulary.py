"""freefall_common's tables agree with the .msg files, the model and the README (no ROS import)."""

import dataclasses
import math
import os
import re
import threading
from pathlib import Path

import pytest

from freefall_common import cockpit, faults, flight, gears, limits, outcomes
from freefall_sim.model import GearFaults

pytestmark = pytest.mark.unit
ROOT = Path(os.environ["FREEFALL_ROOT"])
MSG = ROOT / "freefall_interfaces" / "msg"


def constants(message: str) -> dict[str, int]:
    """``NAME=value`` constants of a .msg file."""
    text = (MSG / f"{message}.msg").read_text()
    return {m[1]: int(m[2]) for m in re.finditer(r"^uint8 (\w+)=(\d+)", text, re.MULTILINE)}


def fields(message: str) -> list[str]:
    """Field names of a .msg file, in order (constants and the header left out)."""
    names = []
    for line in (MSG / f"{message}.msg").read_text().splitlines():
        code = line.split("#", 1)[0].split()  # type, name[=constant], default
        if len(code) >= 2 and "=" not in code[1] and code[1] != "header":
            names.append(code[1])
    return names


def test_phases_and_lights_are_the_message_constants():
    assert constants("GearState") == {p.name: p.value for p in gears.Phase}
    assert constants("GearIndication") == {light.name: light.value for light in cockpit.Light}


def test_the_fault_table_has_one_row_per_fault_command_constant():
    assert constants("FaultCommand") == {f.name: f.code for f in faults.FAULTS}
    assert len(set(faults.NAMES)) == len(faults.FAULTS)


def test_every_gear_fault_sets_a_field_of_the_gears_fault_state_and_every_field_has_its_fault():
    gear_faults = [f for f in faults.FAULTS if f.target is faults.Target.GEAR]
    state_fields = {f.name for f in dataclasses.fields(GearFaults)}
    assert {f.state for f in gear_faults} == state_fields
    healthy = GearFaults()
    for fault in gear_faults:  # a magnitude fault sets a number whose healthy value the range admits or bounds
        default = getattr(healthy, fault.state)
        if fault.magnitude is None:
            assert default is False, fault.name
        else:
            assert fault.magnitude.low <= default <= fault.magnitude.high, fault.name


def test_flight_fields_are_the_messages_in_order():
    assert list(flight.FIELD_NAMES) == fields("FlightCondition")


def test_flight_condition_refuses_each_field_out_of_range_naming_it():
    for spec in flight.FLIGHT_FIELDS:
        for bad in (spec.high + 1.0, spec.low - 1.0, math.nan, math.inf):
            with pytest.raises(flight.FlightConditionError, match=spec.name):
                flight.FlightCondition(**{spec.name: bad})
        assert getattr(flight.FlightCondition(**{spec.name: spec.high}), spec.name) == spec.high


def test_flags_of_angle_fields_say_degrees():
    for spec in flight.FLIGHT_FIELDS:
        assert spec.flag.endswith("-deg") == (spec.unit == "rad")


@pytest.mark.parametrize(
    ("values", "words"),
    [
        ({"lock_energy_min": 10.0, "lock_energy_max": 5.0}, "empty"),
        ({"max_extension_time": -1.0}, "max_extension_time = -1 s is out of range"),
        ({"lock_energy_max": math.nan}, "lock_energy_max = nan is not a finite number"),
    ],
)
def test_gear_limits_refuse_a_bad_limit_naming_it(values, words):
    with pytest.raises(limits.LimitsError, match=re.escape(words)):
        limits.GearLimits(**{**gears.DEFAULT_LIMITS["nose_gear"].as_dict(), **values})


def test_gear_ids_are_unique_and_sides_match_the_swing():
    assert len(set(gears.GEAR_IDS)) == len(gears.GEARS)
    with pytest.raises(ValueError, match="needs a side"):
        gears.Gear("centre_gear", "C", gears.Swing.LATERAL, 0, gears.DEFAULT_LIMITS["nose_gear"])
    with pytest.raises(gears.UnknownGear, match="tail_gear"):
        gears.gear_index("tail_gear")


def test_the_readme_fault_table_is_the_fault_table():
    assert faults.markdown_table() in (ROOT / "README.md").read_text()


def test_outcomes_and_activities_are_the_message_constants():
    assert constants("ExtensionReport") == {o.name: o.value for o in outcomes.Outcome}
    assert constants("SimHeartbeat") == {a.name: a.value for a in outcomes.Activity}


@pytest.mark.parametrize(
    "name, os_name",
    [
        ("freefall-sim-stepper", "sim-stepper"),
        ("freefall_monitor-spin", "monitor-spin"),
        ("freefall-inprocess-executor", "inprocess-execu"),  # Linux keeps 15 bytes
        ("bench-clock", "bench-clock"),
    ],
)
def test_a_rig_thread_bears_its_name_at_the_os_level_without_the_rigs_prefix(name, os_name):
    from freefall_common.threads import NamedThread, os_thread_name

    assert os_thread_name(name) == os_name
    seen: list[str] = []
    thread = NamedThread(
        target=lambda: seen.append(Path(f"/proc/self/task/{threading.get_native_id()}/comm").read_text().strip()),
        name=name,
    )
    thread.start()
    thread.join()
    assert seen == [os_name]
