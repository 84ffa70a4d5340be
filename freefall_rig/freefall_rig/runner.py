"""Run a scenario through the rig and judge its expectations (what ``freefall rig`` does)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from freefall_common import names
from freefall_common.gears import DEFAULT_LIMITS, GEAR_IDS
from freefall_common.limits import LIMIT_NAMES
from freefall_common.outcomes import Outcome
from freefall_common.stamps import nanoseconds
from freefall_common.summary import gear_result, gear_verdict
from freefall_rig.client import stamp_seconds
from freefall_rig.rig import Rig
from freefall_rig.scenario import START_MARGIN, Event, ExtensionExpectation, Scenario

TICK = 0.01  # s, the sim's default tick (lockstep runs step in it)
REPORT_MARGIN = 5.0  # s of sim time past the longest limit before a report is given up on
SETTLE = 3.0  # s of sim time after the last report, for indications that need time (GEAR DISAGREE after 2 s)


@dataclass
class ScenarioResult:
    """What a run produced and which expectations failed."""

    scenario: Scenario
    mode: str
    bag: Path
    reports: list = field(default_factory=list)  # ExtensionReport messages, in order
    reset_stamps: list[float] = field(default_factory=list)  # s: reports stamped later come after that reset
    indication_messages: list[str] = field(default_factory=list)
    late_commands: int = 0  # commands the sim received after their time
    failures: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.failures

    def gears(self, index: int = -1) -> dict[str, dict]:
        """A report's events (the last one's by default) in ``freefall simulate``'s per-gear JSON shape (plus the
        verdict)."""
        if not self.reports:
            return {}
        return {
            e.gear_id: gear_verdict(
                gear_result(
                    locked=nanoseconds(e.lock_time) > 0,
                    extension_time=e.extension_time,
                    kinetic_energy_at_lock=e.kinetic_energy_at_lock,
                    peak_angular_velocity=e.peak_angular_velocity,
                    peak_pressure=e.peak_pressure,
                ),
                time_ok=e.time_ok,
                energy_ok=e.energy_ok,
                detail=e.detail,
            )
            for e in self.reports[index].events
        }

    def document(self) -> dict:
        """The ``--json`` output: ``report`` and ``gears`` are the last extension's, ``extension_reports`` every
        extension's in order."""
        every = [
            {
                "report": {
                    "passed": r.passed,
                    "summary": r.summary,
                    "failed_gear_ids": list(r.failed_gear_ids),
                    "outcome": Outcome(r.outcome).name,
                },
                "gears": self.gears(index),
            }
            for index, r in enumerate(self.reports)
        ]
        return {
            "scenario": self.scenario.name,
            "mode": self.mode,
            "ok": self.ok,
            "failures": self.failures,
            "gears": every[-1]["gears"] if every else {},
            "report": every[-1]["report"] if every else None,
            "reports": len(self.reports),
            "extension_reports": every,
            "indication_messages": self.indication_messages,
            "bag": str(self.bag),
        }


def monitor_parameters(scenario: Scenario) -> dict[str, list[float]]:
    """The monitor's per-gear limit arrays with the scenario's overrides."""
    return {
        name: [float(scenario.limits.get(g, {}).get(name, getattr(DEFAULT_LIMITS[g], name))) for g in GEAR_IDS]
        for name in LIMIT_NAMES
    }


def run_scenario(
    scenario: Scenario,
    *,
    mode: str | None = None,
    bag: Path | None = None,
    in_process: bool = False,
    namespace: str = "",
    domain: int | None = None,
    log_dir: Path | None = None,
) -> ScenarioResult:
    """Start the rig, play the timeline, wait for the reports, stop the rig (the bag is closed on return); the
    nodes' logs go to ``log_dir`` (default: beside the bag). In fast mode the rig keeps no state: the run needs
    only the sim's time, which its holds, heartbeats and the monitor's indications tell (Rig's keep_states)."""
    mode = mode or scenario.mode
    limits = monitor_parameters(scenario)
    with Rig(
        mode,
        bag_dir=bag,
        sim_params=dict(scenario.parameters),
        monitor_params=limits,
        in_process=in_process,
        namespace=namespace,
        domain=domain,
        log_dir=log_dir,
        keep_states=mode != names.FAST,
    ) as rig:
        result = ScenarioResult(scenario, mode, rig.bag)
        # Commands are stamped for their time and sent at once; each must reach the sim before it is due, or
        # it is applied on arrival and commands on different topics arrive in no set order. A fast-mode sim is
        # held while they are sent and delivered (a realtime one has START_MARGIN of wall time for them).
        start = rig.hold() + START_MARGIN
        if scenario.flight_condition:
            rig.set_flight_condition(at=start - START_MARGIN / 2, **scenario.flight_condition)
        events = sorted(scenario.timeline, key=lambda e: e.at)
        for index, event in enumerate(events):
            if event.kind == "reset":
                # fast mode: held where the reset is due (the sim runs up to fast_max_lead ahead of the monitor,
                # and a reset asked for once the monitor was there came seconds late), reset there, still held
                # realtime: a reset command stamped for it, sent now (the reset service, asked for once the
                # monitor had judged that time, came 65-105 ms late: its indications come at 10 Hz of wall time)
                due = start + event.at
                if rig.mode == names.FAST:
                    rig.hold_at(due)
                    rig.resume()
                    rig.wait_held_at(due)
                elif rig.mode == names.LOCKSTEP:
                    _advance(rig, due)
                reset_at = rig.reset(at=due if rig.mode == names.REALTIME else None)  # the reset's tick
                result.reset_stamps.append(reset_at)
                if rig.mode != names.REALTIME and reset_at > due + 2 * TICK + 1e-6:  # (the sim counts a late command)
                    result.late_commands += 1
                # The events after a reset are sent only now: if the sim already runs close to the next one's
                # time, the rest of the timeline moves later, keeping its spacing.
                held = rig.hold()
                if index + 1 < len(events):
                    start += max(0.0, held + START_MARGIN - (start + events[index + 1].at))
            else:
                _send(rig, event, start + event.at)
        rig.resume()
        last = max(e.at for e in scenario.timeline)
        horizon = start + last + max(limits["max_extension_time"]) + REPORT_MARGIN
        expected = scenario.extensions
        released = scenario.released[-1]

        def waiting() -> bool:  # for a report, or for one on a gear released since the last reset
            reports = list(rig.client.reports)
            after = result.reset_stamps[-1] if result.reset_stamps else -math.inf
            judged = {g for r in reports if stamp_seconds(r.header.stamp) > after for g in covered(r)}
            return len(reports) < expected or not released <= judged

        while waiting() and rig.sim_time < horizon:
            _advance(rig, min(rig.sim_time + 0.5, horizon))
        stamps = [stamp_seconds(report.header.stamp) for report in rig.client.reports]
        settled = settle_time(stamps, rig.sim_time, expected)
        _advance(rig, settled)  # and the monitor's judgement of it
        if rig.mode != names.LOCKSTEP:  # lockstep waits for the runner: nothing can be late
            result.late_commands += rig.late_commands(settled - TICK)  # (a late reset the runner counted stays)
        result.reports = list(rig.client.reports)
        result.indication_messages = rig.indication_messages(until=settled)
    result.failures = judge_expectations(scenario, result, expected)
    return result


def settle_time(report_stamps: Sequence[float], sim_time: float, expected: int) -> float:
    """Sim time (s) up to which a run's indications count: SETTLE s after the last report's stamp once the
    ``expected`` reports came, else SETTLE s after ``sim_time`` (the latest state the runner saw).

    Not after ``sim_time`` when the reports came: in fast mode the runner's newest state can trail the monitor's
    report by a second of sim time or more (thousands of states queue for it), and a window counted from there
    ended before a GEAR DISAGREE due 2 s after the lock. Counted from the report, the window is the same sim
    time in every mode, however far the runner trails, and so are the indications it holds."""
    if report_stamps and len(report_stamps) >= expected:
        return max(report_stamps) + SETTLE
    return max([sim_time, *report_stamps]) + SETTLE


def _send(rig: Rig, event: Event, at: float) -> None:
    if event.kind == "release":
        rig.release(event.gear_ids, at=at)
    elif event.kind == "fault":
        rig.inject_fault(event.gear_ids[0] if event.gear_ids else "", event.fault, event.magnitude, at=at)
    elif event.kind == "flight_condition":
        rig.set_flight_condition(at=at, **dict(event.flight))


def _advance(rig: Rig, t: float) -> None:
    """Let the sim reach stamp time ``t``: step in lockstep, wait otherwise."""
    if rig.mode == names.LOCKSTEP:
        ticks = round((t - rig.sim_time) / TICK)
        if ticks > 0:
            rig.step(ticks)
            rig.wait_sim_time(t - TICK / 2)
    else:
        rig.wait_sim_time(t, timeout=rig.allowance(t))


def covered(report: Any) -> set[str]:
    """The gears an ExtensionReport speaks for: judged, failed, or named as not judged."""
    return {e.gear_id for e in report.events} | set(report.failed_gear_ids)


def judge_expectations(scenario: Scenario, result: ScenarioResult, expected_reports: int) -> list[str]:
    """The expectations that the run did not meet, in words."""
    failures = []
    if result.late_commands:
        failures.append(
            f"{result.late_commands} command(s) reached the sim after their time and took effect late "
            "(the machine was too busy for this mode's speed): the run is not the scenario; rerun it"
        )
    exact = scenario.expect_reports
    if exact is None and scenario.expect_extensions:
        exact = len(scenario.expect_extensions)
    if exact is not None and len(result.reports) != exact:
        failures.append(f"expected {exact} extension report(s), got {len(result.reports)}")
    elif exact is None and len(result.reports) < expected_reports:
        failures.append(f"expected at least {expected_reports} extension report(s), got {len(result.reports)}")
    failures += _coverage_failures(scenario, result)
    for index in range(len(result.reports)):
        which = f"extension {index + 1} of {len(result.reports)}: " if len(result.reports) > 1 else ""
        failures += [which + failure for failure in _report_failures(scenario.expectation(index), result, index)]
    for text in scenario.must_show:
        if text not in result.indication_messages:
            failures.append(f"indication {text!r} never shown")
    for text in scenario.must_not_show:
        if text in result.indication_messages:
            failures.append(f"indication {text!r} shown")
    return failures


def _coverage_failures(scenario: Scenario, result: ScenarioResult) -> list[str]:
    """Every gear the timeline released, in exactly one report from the start or reset before its release to the
    next reset (a gear no report judged would leave the run's verdict silent on it)."""
    failures = []
    bounds = [-math.inf, *result.reset_stamps, math.inf]
    segments = scenario.released
    for index, released in enumerate(segments):
        low, high = bounds[index], bounds[index + 1]
        counts = {g: 0 for g in released}
        for report in result.reports:
            if low < stamp_seconds(report.header.stamp) <= high:
                for gear_id in covered(report) & released:
                    counts[gear_id] += 1
        where = f" (after reset {index})" if index else ""
        for gear_id, count in sorted(counts.items()):
            if count == 0:
                failures.append(f"{gear_id}: released{where}, but no extension report judged it")
            elif count > 1:
                failures.append(f"{gear_id}: in {count} extension reports{where}, where one was due")
    return failures


def _report_failures(expected: ExtensionExpectation, result: ScenarioResult, index: int) -> list[str]:
    """How the report of extension ``index`` differs from what was expected of it."""
    failures = []
    report = result.reports[index]
    if report.passed != expected.passed:
        failures.append(f"expected the monitor to say {'PASS' if expected.passed else 'FAIL'}: {report.summary}")
    gears = result.gears(index)
    for gear_id, expectation in expected.gears.items():
        gear = gears.get(gear_id)
        if gear is None:
            failures.append(f"{gear_id}: not in the report (not released?)")
            continue
        if expectation.locked is not None and gear["locked"] != expectation.locked:
            failures.append(f"{gear_id}: expected {'locked' if expectation.locked else 'not locked'}, {gear['detail']}")
        if (
            expectation.time
            and gear["locked"]
            and not (expectation.time[0] <= gear["extension_time"] <= expectation.time[1])
        ):
            failures.append(
                f"{gear_id}: extension time {gear['extension_time']:.3f} s outside "
                f"[{expectation.time[0]:g}, {expectation.time[1]:g}] s"
            )
        if (
            expectation.energy
            and gear["locked"]
            and not (expectation.energy[0] <= gear["kinetic_energy_at_lock"] <= expectation.energy[1])
        ):
            failures.append(
                f"{gear_id}: lock energy {gear['kinetic_energy_at_lock']:.2f} J outside "
                f"[{expectation.energy[0]:g}, {expectation.energy[1]:g}] J"
            )
    return failures
