"""Recompute the monitor's verdict from a recording (no ROS): what ``freefall replay`` prints.

The recording's messages are fed, in the order the monitor wrote them, to the same checks the live node runs,
so a bag gives the verdict the live monitor published (tests compare them).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from freefall_monitor.checks import (
    DEFAULT_LIMITS,
    ExtensionJudge,
    GearIndicator,
    GearLimits,
    Report,
    limits_from_diagnostics,
    release_time_of,
    stamp_of,
)
from freefall_monitor.recorder import read_messages
from freefall_sim import names

SERIES_FIELDS = ("angle", "angular_velocity", "kinetic_energy")
PRESSURE_FIELDS = ("extend_chamber_pressure", "retract_chamber_pressure")


@dataclass
class Replay:
    """What a recording holds: the recomputed verdict, what the live monitor said, and the time series."""

    reports: list[Report] = field(default_factory=list)
    indication_messages: list[str] = field(default_factory=list)  # each message once, in order of appearance
    recorded_reports: list[object] = field(default_factory=list)  # ExtensionReport messages in the bag
    recorded_lock_events: list[object] = field(default_factory=list)
    series: dict[str, list[float]] = field(default_factory=dict)
    states: int = 0


def recorded_limits(path: Path) -> dict[str, GearLimits] | None:
    """The limits the recording monitor judged with (from its diagnostics in the bag), if recorded."""
    return limits_from_diagnostics(msg for _, _, msg in read_messages(path, {names.DIAGNOSTICS}))


def replay(path: Path, limits: dict[str, GearLimits] | None = None, disagree_time: float = 2.0) -> Replay:
    """Replay a recording through the checks, with ``limits``, else the recorded ones, else the defaults."""
    limits = limits or recorded_limits(path) or dict(DEFAULT_LIMITS)
    judge, indicator = ExtensionJudge(limits), GearIndicator(limits, disagree_time)
    result = Replay()
    result.series = {"time": []} | {f"{g}.{f}": [] for g in names.GEAR_IDS for f in SERIES_FIELDS + PRESSURE_FIELDS}
    last_state = None
    topics = {names.RIG_STATE, names.CMD_RELEASE, names.REPORT, names.LOCK_EVENTS}
    for topic, _, msg in read_messages(path, topics):
        if topic == names.CMD_RELEASE:
            if last_state is not None:
                pulled = release_time_of(msg, last_state)
                judge.command_release(pulled, list(msg.gear_ids))
                indicator.command_release(pulled, list(msg.gear_ids))
        elif topic == names.REPORT:
            result.recorded_reports.append(msg)
        elif topic == names.LOCK_EVENTS:
            result.recorded_lock_events.append(msg)
        else:
            last_state = msg
            result.states += 1
            resets = judge.resets
            _, report = judge.update(msg)
            if judge.resets != resets:
                indicator.reset()
            if report is not None:
                result.reports.append(report)
            for text in indicator.update(msg)[1]:
                if text not in result.indication_messages:
                    result.indication_messages.append(text)
            result.series["time"].append(stamp_of(msg))
            for gear, actuator in zip(msg.gears, msg.hydraulics.actuators):
                for f in SERIES_FIELDS:
                    result.series[f"{gear.gear_id}.{f}"].append(getattr(gear, f))
                for f in PRESSURE_FIELDS:
                    result.series[f"{gear.gear_id}.{f}"].append(getattr(actuator, f))
    return result
