"""Recompute the monitor's verdict from a recording (no ROS): what ``freefall replay`` prints.

The recording's messages are fed, in the order the monitor wrote them, to the same checks the live node runs,
so a bag gives the verdict the live monitor published (tests compare them).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from freefall_common import names
from freefall_common.gears import DEFAULT_LIMITS, GEAR_IDS
from freefall_common.limits import GearLimits
from freefall_monitor.checks import Report, State, limits_from_diagnostics, stamp_of
from freefall_monitor.decoding import rig_decoders
from freefall_monitor.monitor import Monitor
from freefall_monitor.reading import Damage, RawMessage, Scan, messages

SERIES_FIELDS = ("angle", "angular_velocity", "kinetic_energy")
PRESSURE_FIELDS = ("extend_chamber_pressure", "retract_chamber_pressure")


@dataclass
class Replay:
    """What a recording holds: the recomputed verdict, what the live monitor said, and the time series."""

    reports: list[Report] = field(default_factory=list)
    indication_messages: list[str] = field(default_factory=list)  # each message once, in order of appearance
    recorded_reports: list[State] = field(default_factory=list)  # ExtensionReport messages in the bag
    recorded_lock_events: list[State] = field(default_factory=list)
    series: dict[str, list[float]] = field(default_factory=dict)
    states: int = 0
    damage: list[Damage] = field(default_factory=list)  # what of the recording could not be read
    incomplete: list[str] = field(default_factory=list)  # files whose recorder did not close them
    limits: dict[str, GearLimits] = field(default_factory=lambda: dict(DEFAULT_LIMITS))  # what it was judged with


def replay(path: Path, limits: dict[str, GearLimits] | None = None, disagree_time: float = 2.0) -> Replay:
    """Replay a recording through the monitor, with ``limits``, else the recorded ones (the first the recording
    monitor published in its diagnostics), else the defaults.

    One pass over the recording: the messages before the recorded limits wait for them (the monitor publishes
    them when it starts), then go to the monitor in their order, as do all after them."""
    result = Replay()
    result.series = {"time": list[float]()} | {
        f"{g}.{f}": [] for g in GEAR_IDS for f in SERIES_FIELDS + PRESSURE_FIELDS
    }
    topics = {names.RIG_STATE, names.CMD_RELEASE, names.REPORT, names.LOCK_EVENTS}
    monitor = None if limits is None else Monitor(limits, disagree_time)
    waiting: list[RawMessage] = []  # read before the recorded limits
    scan = Scan("", [])
    for message in messages(path, topics if monitor is not None else topics | {names.DIAGNOSTICS}, scan):
        if message.topic == names.DIAGNOSTICS:
            found = None if monitor is not None else limits_from_diagnostics([_decoded(message)])
            if found is not None:
                monitor = Monitor(found, disagree_time)
                _feed_all(monitor, result, waiting)
        elif monitor is None:
            waiting.append(message)
        else:
            _feed(monitor, result, message.topic, _decoded(message))
    if monitor is None:  # no limits recorded
        monitor = Monitor(dict(DEFAULT_LIMITS), disagree_time)
        _feed_all(monitor, result, waiting)
    result.limits = monitor.limits
    result.damage, result.incomplete = scan.damage, scan.incomplete
    return result


def _decoded(message: RawMessage) -> State:
    return rig_decoders().decode(message.data, message.msgtype)


def _feed_all(monitor: Monitor, result: Replay, waiting: list[RawMessage]) -> None:
    """The messages that waited for the limits, in their order (``waiting`` is emptied)."""
    for message in waiting:
        _feed(monitor, result, message.topic, _decoded(message))
    waiting.clear()


def _feed(monitor: Monitor, result: Replay, topic: str, msg: State) -> None:
    """One recorded message to the monitor; what it says, and the state's series, into ``result``."""
    if topic == names.CMD_RELEASE:
        monitor.release_commanded(msg, list(msg.gear_ids))
    elif topic == names.REPORT:
        result.recorded_reports.append(msg)
    elif topic == names.LOCK_EVENTS:
        result.recorded_lock_events.append(msg)
    else:
        result.states += 1
        judgement = monitor.update(msg)
        if judgement.report is not None:
            result.reports.append(judgement.report)
        for text in judgement.messages:
            if text not in result.indication_messages:
                result.indication_messages.append(text)
        result.series["time"].append(stamp_of(msg))
        for gear, actuator in zip(msg.gears, msg.hydraulics.actuators):
            for f in SERIES_FIELDS:
                result.series[f"{gear.gear_id}.{f}"].append(getattr(gear, f))
            for f in PRESSURE_FIELDS:
                result.series[f"{gear.gear_id}.{f}"].append(getattr(actuator, f))
