"""Scenario files: a scripted emergency extension, validated before anything starts, and its runner.

Schema (YAML; times in s, SI units, radians; every key optional except ``timeline``)::

    name: roll-left                       # defaults to the file name
    description: text
    mode: fast                            # realtime | fast | lockstep (the command line may override)
    flight_condition: {roll: -0.08}       # initial condition: fields of FlightCondition, applied before t = 0
    parameters: {fluid.temperature: -20}  # model parameters (keys of config/nominal.yaml) for freefall_sim
    limits:                               # the monitor's limits, per gear
      nose_gear: {max_extension_time: 12, lock_energy_min: 2, lock_energy_max: 120}
    timeline:                             # commands at scenario times (t = 0 is the start of the run)
      - {at: 0.5, fault: {gear: nose_gear, type: NAME, magnitude: 0}}  # NAME: see freefall_common.faults
      - {at: 1.0, flight_condition: {roll: 0.1}}
      - {at: 1.0, release: all}           # or a list of gear ids
      - {at: 25.0, reset: true}
    expect:                               # all optional
      passed: true                        # the monitor's verdict (default true: a FAIL fails the run)
      reports: 1                          # how many extension reports the run produces (default: at least one
                                          # per release after the start or a reset, every released gear in one)
      gears:
        nose_gear: {locked: true, time: [6.0, 7.5], energy: [5, 80]}
      extensions:                         # one entry per extension report, in order; each entry's
        - {passed: false, gears: {nose_gear: {locked: false}}}  # passed / gears replace the ones above
        - {}                              # for that extension ({}: as above)
      indication: {must: [GEAR DISAGREE], must_not: [GEAR NOT DOWN]}

``passed`` and ``gears`` are checked on every extension's report (a run with a reset and a second release has
two), unless ``extensions`` says otherwise for one of them; the indication over the whole run.

A bad scenario raises :class:`ScenarioError` naming the file, the line and the field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from freefall_common import faults, flight, names, yamlfile
from freefall_common.cockpit import MESSAGES
from freefall_common.gears import DEFAULT_LIMITS, GEAR_IDS
from freefall_common.limits import LIMIT_FIELDS, GearLimits, LimitsError

START_MARGIN = 0.5  # s between the scenario's t = 0 and the sim time at which the runner starts


class ScenarioError(ValueError):
    """A scenario file that cannot run; the message names the file, line and field."""


class _Loader(yamlfile.StrictLoader):
    """Keeps the line of every mapping key (``mapping.lines[key]``); refuses a key given twice."""


class LineDict(dict):
    lines: dict


def _construct_mapping(loader: _Loader, node: yaml.MappingNode) -> LineDict:
    mapping = LineDict(loader.construct_mapping(node, deep=True))
    mapping.lines = {loader.construct_object(k, deep=True): k.start_mark.line + 1 for k, _ in node.value}
    mapping.lines["__self__"] = node.start_mark.line + 1
    return mapping


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


@dataclass(frozen=True)
class Event:
    """One timeline entry."""

    at: float  # s after the scenario start
    kind: str  # release | fault | flight_condition | reset
    line: int = 0  # where the file gives it
    gear_ids: tuple[str, ...] = ()
    fault: str = ""
    magnitude: float = 0.0
    flight: tuple[tuple[str, float], ...] = ()


@dataclass
class GearExpectation:
    locked: bool | None = None
    time: tuple[float, float] | None = None
    energy: tuple[float, float] | None = None


@dataclass(frozen=True)
class ExtensionExpectation:
    """What one extension's report must say."""

    passed: bool = True
    gears: dict[str, GearExpectation] = field(default_factory=dict)


@dataclass
class Scenario:
    """A validated scenario."""

    name: str
    path: Path | None
    description: str = ""
    mode: str = names.FAST
    flight_condition: dict[str, float] = field(default_factory=dict)
    parameters: dict[str, object] = field(default_factory=dict)
    limits: dict[str, dict[str, float]] = field(default_factory=dict)
    timeline: list[Event] = field(default_factory=list)
    expect_passed: bool = True
    expect_reports: int | None = None
    expect_gears: dict[str, GearExpectation] = field(default_factory=dict)
    expect_extensions: list[ExtensionExpectation] = field(default_factory=list)  # per report; empty: all alike
    must_show: list[str] = field(default_factory=list)
    must_not_show: list[str] = field(default_factory=list)

    @property
    def released(self) -> list[set[str]]:
        """The gears the timeline releases from the start to the first reset, from there to the next, and so on."""
        segments: list[set[str]] = [set()]
        for event in sorted(self.timeline, key=lambda e: e.at):
            if event.kind == "reset":
                segments.append(set())
            elif event.kind == "release":
                segments[-1] |= set(event.gear_ids or GEAR_IDS)
        return segments

    @property
    def extensions(self) -> int:
        """Extension reports the timeline leads to at least: one per release that follows the start or a reset
        (gears released after the report of the ones before them make one more)."""
        return sum(1 for gears in self.released if gears)

    def expectation(self, index: int) -> ExtensionExpectation:
        """What the report of extension ``index`` (0-based) must say."""
        if index < len(self.expect_extensions):
            return self.expect_extensions[index]
        return ExtensionExpectation(self.expect_passed, self.expect_gears)


class _Checker:
    def __init__(self, origin: str) -> None:
        self.origin = origin

    def fail(self, where: dict, key: str | None, text: str) -> None:
        lines = getattr(where, "lines", {})
        line = lines.get(key, lines.get("__self__")) if key is not None else lines.get("__self__")
        at = f"line {line}: " if line else ""
        name = f"'{key}' " if key is not None else ""
        raise ScenarioError(f"{self.origin}: {at}{name}{text}")

    def mapping(self, where: dict, key: str, value: object) -> dict:
        if not isinstance(value, dict):
            self.fail(where, key, f"must be a mapping, not {type(value).__name__}")
        return value

    def number(self, where: dict, key: str, value: object, low: float = -math.inf, high: float = math.inf) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            self.fail(where, key, f"must be a finite number, not {value!r}")
        if not low <= value <= high:
            self.fail(where, key, f"= {value:g} is out of range; allowed [{low:g}, {high:g}]")
        return float(value)

    def keys(self, where: dict, allowed: tuple[str, ...]) -> None:
        for key in where:
            if key not in allowed:
                self.fail(where, key, f"is not a known field here; allowed: {', '.join(allowed)}")

    def band(self, where: dict, key: str, value: object) -> tuple[float, float]:
        if not isinstance(value, list) or len(value) != 2:
            self.fail(where, key, "must be [low, high]")
        low, high = (self.number(where, key, v) for v in value)
        if low > high:
            self.fail(where, key, f"[{low:g}, {high:g}] is empty (low above high)")
        return low, high

    def gear(self, where: dict, key: str, value: object) -> str:
        if value not in GEAR_IDS:
            self.fail(where, key, f"{value!r} is not a gear id; allowed: {', '.join(GEAR_IDS)}")
        return value


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file (ScenarioError on any problem, before anything starts)."""
    path = Path(path)
    try:
        data = yamlfile.load(path, _Loader)
    except yamlfile.YamlFileError as err:
        raise ScenarioError(str(err)) from None
    return parse_scenario(data, str(path), path.stem, path)


def parse_scenario(data: object, origin: str, default_name: str, path: Path | None = None) -> Scenario:
    """Validate scenario data (as loaded from YAML)."""
    from freefall_sim.model import ParameterError, load_nominal

    check = _Checker(origin)
    if not isinstance(data, dict):
        raise ScenarioError(f"{origin}: a scenario is a mapping with at least 'timeline'")
    check.keys(data, ("name", "description", "mode", "flight_condition", "parameters", "limits", "timeline", "expect"))
    scenario = Scenario(
        name=str(data.get("name", default_name)), path=path, description=str(data.get("description", ""))
    )
    mode = data.get("mode", names.FAST)
    if mode not in names.MODES:
        check.fail(data, "mode", f"{mode!r}: allowed {', '.join(names.MODES)}")
    scenario.mode = mode
    if "flight_condition" in data:
        scenario.flight_condition = _flight(check, check.mapping(data, "flight_condition", data["flight_condition"]))
    if "parameters" in data:
        params = check.mapping(data, "parameters", data["parameters"])
        try:
            values = load_nominal().with_values(params, f"{origin}: parameters")
            from freefall_sim.model import cross_check  # builds the model: imports numba (a bad value is told first)

            cross_check(values)
        except ParameterError as err:
            raise ScenarioError(f"{origin}: line {getattr(params, 'lines', {}).get('__self__', '?')}: {err}") from None
        scenario.parameters = dict(params)
    if "limits" in data:
        limits = check.mapping(data, "limits", data["limits"])
        for gear_id, values in limits.items():
            check.gear(limits, gear_id, gear_id)
            values = check.mapping(limits, gear_id, values)
            check.keys(values, tuple(spec.name for spec in LIMIT_FIELDS))
            given = {
                spec.name: check.number(values, spec.name, values[spec.name], spec.low, spec.high)
                for spec in LIMIT_FIELDS
                if spec.name in values
            }
            try:
                GearLimits(**{**DEFAULT_LIMITS[gear_id].as_dict(), **given})
            except LimitsError as err:
                check.fail(limits, gear_id, str(err))
            scenario.limits[gear_id] = given
    if "timeline" not in data:
        check.fail(data, None, "needs a 'timeline' (a list of commands)")
    timeline = data["timeline"]
    if not isinstance(timeline, list) or not timeline:
        check.fail(data, "timeline", "must be a non-empty list of commands")
    for entry in timeline:
        scenario.timeline.append(_event(check, data, entry))
    _check_releases(check, scenario.timeline)
    if "expect" in data:
        _expect(check, check.mapping(data, "expect", data["expect"]), scenario)
    return scenario


def _check_releases(check: _Checker, timeline: list[Event]) -> None:
    """Refuse a release of a gear already released since the start or the last reset (the sim would refuse it)."""
    released: set[str] = set()
    for event in sorted(timeline, key=lambda e: e.at):
        if event.kind == "reset":
            released.clear()
        elif event.kind == "release":
            wanted = set(event.gear_ids or GEAR_IDS)
            again = sorted(wanted & released)
            if again:
                line = f"line {event.line}: " if event.line else ""
                raise ScenarioError(
                    f"{check.origin}: {line}'release' at {event.at:g} s releases {', '.join(again)} again "
                    "(released before, with no reset in between)"
                )
            released |= wanted


def _flight(check: _Checker, values: dict) -> dict[str, float]:
    check.keys(values, flight.FIELD_NAMES)
    return {k: check.number(values, k, v, flight.BY_NAME[k].low, flight.BY_NAME[k].high) for k, v in values.items()}


def _event(check: _Checker, data: dict, entry: object) -> Event:
    if not isinstance(entry, dict):
        check.fail(data, "timeline", f"entries are mappings like {{at: 1.0, release: all}}, not {entry!r}")
    if "at" not in entry:
        check.fail(entry, None, "timeline entry needs 'at' (s)")
    at = check.number(entry, "at", entry["at"], 0.0, 3600.0)
    kinds = [k for k in ("release", "fault", "flight_condition", "reset") if k in entry]
    check.keys(entry, ("at", "release", "fault", "flight_condition", "reset"))
    if len(kinds) != 1:
        check.fail(entry, None, "timeline entry needs exactly one of release, fault, flight_condition, reset")
    kind = kinds[0]
    value = entry[kind]
    line = getattr(entry, "lines", {}).get("__self__", 0)
    if kind == "release":
        if value == "all":
            return Event(at, kind, line)
        if not isinstance(value, list) or not value:
            check.fail(entry, "release", "must be 'all' or a list of gear ids")
        gear_ids = tuple(check.gear(entry, "release", g) for g in value)
        if len(set(gear_ids)) != len(gear_ids):
            check.fail(entry, "release", f"{list(gear_ids)} names a gear twice")
        return Event(at, kind, line, gear_ids=gear_ids)
    if kind == "fault":
        fault = check.mapping(entry, "fault", value)
        check.keys(fault, ("gear", "type", "magnitude"))
        if fault.get("type") not in faults.NAMES:
            check.fail(fault, "type", f"{fault.get('type')!r}: allowed {', '.join(faults.NAMES)}")
        gear = fault.get("gear", "")
        if gear:
            check.gear(fault, "gear", gear)
        magnitude = check.number(fault, "magnitude", fault.get("magnitude", 0.0))
        try:
            faults.validate_fault(gear, faults.BY_NAME[fault["type"]].code, magnitude)
        except faults.FaultError as err:
            check.fail(fault, "magnitude", str(err))
        return Event(at, kind, line, gear_ids=(gear,) if gear else (), fault=fault["type"], magnitude=magnitude)
    if kind == "flight_condition":
        return Event(at, kind, line, flight=tuple(_flight(check, check.mapping(entry, kind, value)).items()))
    if value is not True:
        check.fail(entry, "reset", "must be true")
    return Event(at, "reset", line)


def _expect(check: _Checker, expect: dict, scenario: Scenario) -> None:
    check.keys(expect, ("passed", "reports", "gears", "extensions", "indication"))
    scenario.expect_passed = _passed(check, expect, scenario.expect_passed)
    if "reports" in expect:
        reports = check.number(expect, "reports", expect["reports"], 0, 100)
        if not reports.is_integer():
            check.fail(expect, "reports", f"= {reports:g} is not a whole number of reports")
        scenario.expect_reports = int(reports)
    scenario.expect_gears = _gears(check, expect, {})
    if "extensions" in expect:
        entries = expect["extensions"]
        wanted = scenario.expect_reports if scenario.expect_reports is not None else scenario.extensions
        if not isinstance(entries, list) or len(entries) != wanted:
            check.fail(
                expect,
                "extensions",
                f"must be a list with one entry per extension report the run produces ({wanted}: expect.reports, "
                f"else one per release after the start or a reset), not {entries!r}",
            )
        for entry in entries:
            entry = check.mapping(expect, "extensions", entry)
            check.keys(entry, ("passed", "gears"))
            scenario.expect_extensions.append(
                ExtensionExpectation(
                    _passed(check, entry, scenario.expect_passed), _gears(check, entry, scenario.expect_gears)
                )
            )
    if "indication" in expect:
        indication = check.mapping(expect, "indication", expect["indication"])
        check.keys(indication, ("must", "must_not"))
        for key, target in (("must", scenario.must_show), ("must_not", scenario.must_not_show)):
            for text in indication.get(key, []):
                if text not in MESSAGES:
                    check.fail(
                        indication, key, f"{text!r} is not an indication message; allowed: {', '.join(MESSAGES)}"
                    )
                target.append(text)


def _passed(check: _Checker, where: dict, default: bool) -> bool:
    """``where['passed']``, or ``default`` when not given."""
    if "passed" not in where:
        return default
    if not isinstance(where["passed"], bool):
        check.fail(where, "passed", "must be true or false")
    return where["passed"]


def _gears(check: _Checker, where: dict, default: dict[str, GearExpectation]) -> dict[str, GearExpectation]:
    """The per-gear expectations of ``where['gears']``, or ``default`` when not given."""
    if "gears" not in where:
        return default
    gears = check.mapping(where, "gears", where["gears"])
    expectations = {}
    for gear_id, values in gears.items():
        check.gear(gears, gear_id, gear_id)
        values = check.mapping(gears, gear_id, values)
        check.keys(values, ("locked", "time", "energy"))
        expectation = GearExpectation()
        if "locked" in values:
            if not isinstance(values["locked"], bool):
                check.fail(values, "locked", "must be true or false")
            expectation.locked = values["locked"]
        if "time" in values:
            expectation.time = check.band(values, "time", values["time"])
        if "energy" in values:
            expectation.energy = check.band(values, "energy", values["energy"])
        expectations[gear_id] = expectation
    return expectations
