"""The monitor's judgement as pure functions over a stream of rig states (no ROS import).

The live node and ``freefall replay`` drive the same :class:`~freefall_monitor.monitor.Monitor` with the same
states (from the topic, or from the bag the node recorded), so the same bag gives the same verdict.

A *state* is anything shaped like ``freefall_interfaces/RigState`` (an rclpy message, or the object rosbags
deserializes): ``header.stamp``, ``session_id``, ``reset_count`` and ``gears[i].{gear_id, phase, angle,
angular_velocity, kinetic_energy, uplock_sensor, downlock_sensor, extension_time, kinetic_energy_at_lock,
release_time, peak_angular_velocity, peak_pressure}`` plus ``hydraulics.actuators[i].{extend,retract}_
chamber_pressure``.

freefall_sim says in every state when each gear was released, its peaks since then and, once locked, its
solver-located extension time and lock energy: the monitor judges from those, so it judges exactly, and it
can judge an extension it joined late. The sim's ``session_id`` and ``reset_count`` tell a restarted or a reset
sim: an extension that such a change cuts short is reported INTERRUPTED, never timed out. A stream without these
fields (another source: empty ``session_id``) is judged from what the states show at tick resolution: released
at the stamp of the last up-locked state (or when a release command said), locked at the first down-locked
state with the energy of the last state in transit, peaks from the states.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from freefall_common.cockpit import GEAR_DISAGREE, GEAR_NOT_DOWN, Light
from freefall_common.gears import DEFAULT_LIMITS, DOWNLOCK_ANGLE, GEAR_IDS, UPLOCK_ANGLE, Phase
from freefall_common.limits import LIMIT_NAMES, GearLimits
from freefall_common.outcomes import Outcome
from freefall_common.stamps import nanoseconds, seconds
from freefall_common.summary import gear_result, gear_verdict

LIMITS_STATUS = "freefall_monitor: limits"  # the diagnostics status carrying the limits in force (into the bag)
# A state: an rclpy RigState or the object rosbags deserializes (duck-typed, see the module's docstring).
State = Any


def stamp_of(state: State) -> float:
    """A state's header stamp (s)."""
    return seconds(state.header.stamp)


def release_time_of(command: State, last_state: State) -> float:
    """When a ReleaseCommand seen after ``last_state`` pulls the handle (s): at its stamp when that lies ahead
    (the sim applies it then), else now, the last state's time (a zero stamp means now)."""
    return max(stamp_of(command), stamp_of(last_state))


def sim_release_time(gear: State) -> float | None:
    """When the sim says this gear was released (s), or None (not released, or a source that does not say)."""
    stamp = getattr(gear, "release_time", None)
    return seconds(stamp) if stamp is not None and nanoseconds(stamp) > 0 else None


def identity(state: State) -> tuple[str, int] | None:
    """``(session_id, reset_count)`` of a state of freefall_sim, or None for a source that does not say."""
    session = getattr(state, "session_id", "")
    return (session, int(state.reset_count)) if session else None


@dataclass
class GearVerdict:
    """One gear's extension result (the fields of a LockEvent)."""

    gear_id: str
    release_time: float  # s
    lock_time: float | None  # s; None when it timed out
    extension_time: float  # s, release to lock (or to the timeout)
    kinetic_energy_at_lock: float  # J (0 when not locked)
    peak_angular_velocity: float  # rad/s
    peak_pressure: float  # Pa
    time_ok: bool
    energy_ok: bool
    detail: str

    @property
    def locked(self) -> bool:
        return self.lock_time is not None

    @property
    def passed(self) -> bool:
        return self.time_ok and self.energy_ok

    def summary(self) -> dict[str, float | bool | str | None]:
        """The per-gear JSON object of ``freefall simulate`` (same shape) with the verdict."""
        result = gear_result(
            locked=self.locked,
            extension_time=self.extension_time,
            kinetic_energy_at_lock=self.kinetic_energy_at_lock,
            peak_angular_velocity=self.peak_angular_velocity,
            peak_pressure=self.peak_pressure,
        )
        return gear_verdict(result, time_ok=self.time_ok, energy_ok=self.energy_ok, detail=self.detail)


@dataclass
class Report:
    """The verdict of one emergency extension (the fields of an ExtensionReport)."""

    verdicts: list[GearVerdict]  # the gears judged (all released gears when JUDGED)
    time: float  # s, when the extension ended for the monitor
    outcome: Outcome = Outcome.JUDGED
    reason: str = ""  # why it was not judged (INTERRUPTED, NOT_JUDGED)
    unjudged: list[str] = field(default_factory=list)  # released gears without a verdict
    note: str = ""  # e.g. that the monitor joined after the release
    release_time: float | None = None  # s, the extension's first release (None: not known, e.g. joined late)

    @property
    def failed_gear_ids(self) -> list[str]:
        return [v.gear_id for v in self.verdicts if not v.passed] + self.unjudged

    @property
    def passed(self) -> bool:
        return self.outcome is Outcome.JUDGED and not self.failed_gear_ids

    @property
    def summary(self) -> str:
        parts = [f"{v.gear_id} {'ok' if v.passed else 'FAIL'}: {v.detail}" for v in self.verdicts]
        if self.outcome is Outcome.JUDGED:
            head = "PASS" if self.passed else "FAIL"
        else:
            head = f"{self.outcome.name.replace('_', ' ')} ({self.reason})"
            parts += [f"{g} not judged" for g in self.unjudged]
        text = head + " - " + "; ".join(parts)
        return text + (f" [{self.note}]" if self.note else "")


@dataclass
class _Track:
    release_time: float | None = None  # s
    commanded_at: float | None = None  # s, a release command seen (streams that do not say when it released)
    last_transit_energy: float = 0.0
    peak_angular_velocity: float = 0.0
    peak_pressure: float = 0.0
    verdict: GearVerdict | None = None
    unobserved: bool = False  # moving or locked when the monitoring started, and the stream does not say since when

    @property
    def started(self) -> bool:
        return self.release_time is not None or self.commanded_at is not None


def judge_gear(
    gear_id: str,
    limits: GearLimits,
    release_time: float,
    lock_time: float | None,
    now: float,
    kinetic_energy: float,
    peak_angular_velocity: float,
    peak_pressure: float,
    extension_time: float | None = None,
) -> GearVerdict:
    """The verdict on one gear's extension from its measured times and energy; ``extension_time`` (s) is the
    sim's own when it gives one (else lock_time - release_time)."""
    if lock_time is None:
        waited = now - release_time
        return GearVerdict(
            gear_id,
            release_time,
            None,
            waited,
            0.0,
            peak_angular_velocity,
            peak_pressure,
            False,
            False,
            f"not down-locked within {limits.max_extension_time:g} s",
        )
    extension = lock_time - release_time if extension_time is None else extension_time
    time_ok = extension <= limits.max_extension_time
    energy_ok = limits.lock_energy_min <= kinetic_energy <= limits.lock_energy_max
    words = [f"locked in {extension:.3f} s" + ("" if time_ok else f" > {limits.max_extension_time:g} s limit")]
    if kinetic_energy < limits.lock_energy_min:
        words.append(f"lock energy {kinetic_energy:.2f} J below {limits.lock_energy_min:g} J (may not lock)")
    elif kinetic_energy > limits.lock_energy_max:
        words.append(f"lock energy {kinetic_energy:.2f} J above {limits.lock_energy_max:g} J (structural impact)")
    else:
        words.append(
            f"lock energy {kinetic_energy:.2f} J within [{limits.lock_energy_min:g}, {limits.lock_energy_max:g}] J"
        )
    return GearVerdict(
        gear_id,
        release_time,
        lock_time,
        extension,
        kinetic_energy,
        peak_angular_velocity,
        peak_pressure,
        time_ok,
        energy_ok,
        ", ".join(words),
    )


def _first_release(tracks: dict[str, _Track]) -> float | None:
    """The first release time (s) of these gears, from the sim's stamp or the release command seen."""
    times = [t.release_time if t.release_time is not None else t.commanded_at for t in tracks.values()]
    known = [t for t in times if t is not None]
    return min(known) if known else None


@dataclass
class JudgeStep:
    """What one state did to the judgement."""

    lock_events: list[GearVerdict]  # gears whose verdict became final with this state
    report: Report | None  # a report now due (the extension's, or one that says why it was not judged)
    new_extension: bool  # the sim restarted or was reset: a new extension starts from this state


@dataclass
class ExtensionJudge:
    """Follows the state stream; returns gear verdicts as gears lock or time out and a report when done."""

    limits: dict[str, GearLimits] = field(default_factory=lambda: dict(DEFAULT_LIMITS))
    _tracks: dict[str, _Track] = field(default_factory=lambda: {g: _Track() for g in GEAR_IDS})
    _previous: State | None = None
    _reported: set[str] = field(default_factory=set)  # gears a report has covered since the start or a reset
    _joined: float | None = None  # s, the stamp of the first state the monitor saw

    def command_release(self, time: float, gear_ids: list[str]) -> None:
        """A release command seen at ``time`` (s): for a stream that does not say when a gear was released, a
        gear that never moves times out from here."""
        if self._previous is not None and identity(self._previous) is not None:
            return  # freefall_sim says when it released (or refused to)
        for gear_id in gear_ids or GEAR_IDS:
            track = self._tracks.get(gear_id)
            if track is not None and not track.started:
                track.commanded_at = time

    def update(self, state: State) -> JudgeStep:
        """Feed one state (in stamp order)."""
        now = stamp_of(state)
        previous, self._previous = self._previous, state
        report, new_extension = None, False
        if previous is None:
            self._joined = now
        else:
            change = self._change(previous, state)
            if change:
                report = self._interrupted(stamp_of(previous), change)
                self._start_over()
                previous, new_extension = None, True
        finished: list[GearVerdict] = []
        for index, gear in enumerate(state.gears):
            track = self._tracks[gear.gear_id]
            if track.verdict is None and not track.unobserved:
                self._follow(track, gear, state.hydraulics.actuators[index], previous, now)
                if track.verdict is not None:
                    finished.append(track.verdict)
        report = report or self._due(now)
        return JudgeStep(finished, report, new_extension)

    def _change(self, previous: State, state: State) -> str:
        """Why a new extension starts with ``state`` (a restarted or reset sim), or ''."""
        before, after = identity(previous), identity(state)
        if before is not None and after is not None:
            if before[0] != after[0]:  # the new sim's time is a clock of its own
                return (
                    f"freefall_sim restarted at {stamp_of(state):.3f} s (session {before[0][:8]} -> {after[0][:8]})"
                    + self._since_release(stamp_of(previous), "its last state ")
                )
            return self._reset_reason(state) if before[1] != after[1] else ""
        # a stream that does not say: a reset shows as every gear back up-locked after a report
        if (
            self._reported
            and all(g.phase == Phase.UPLOCKED for g in state.gears)
            and any(g.phase != Phase.UPLOCKED for g in previous.gears)
        ):
            return self._reset_reason(state)
        return ""

    def _reset_reason(self, state: State) -> str:
        return f"the rig was reset at {stamp_of(state):.3f} s" + self._since_release(stamp_of(state))

    def _follow(self, track: _Track, gear: State, actuator: State, previous: State | None, now: float) -> None:
        released = sim_release_time(gear)
        if track.release_time is None:
            if released is not None:
                track.release_time = released
            elif previous is None:
                if gear.phase != Phase.UPLOCKED:
                    track.unobserved = True  # already on its way, and the stream does not say since when
                return
            elif (
                gear.phase == Phase.IN_TRANSIT and previous.gears[GEAR_IDS.index(gear.gear_id)].phase == Phase.UPLOCKED
            ):
                track.release_time = stamp_of(previous)
        if released is not None:  # the sim's own peaks since the release, up to the lock
            track.peak_angular_velocity, track.peak_pressure = gear.peak_angular_velocity, gear.peak_pressure
        elif track.release_time is not None and gear.phase == Phase.IN_TRANSIT:
            track.last_transit_energy = gear.kinetic_energy
            track.peak_angular_velocity = max(track.peak_angular_velocity, abs(gear.angular_velocity))
            track.peak_pressure = max(
                track.peak_pressure, actuator.extend_chamber_pressure, actuator.retract_chamber_pressure
            )
        limits = self.limits[gear.gear_id]
        if gear.phase == Phase.DOWNLOCKED and track.release_time is not None:
            exact = getattr(gear, "extension_time", 0.0)  # the sim's solver-located lock, when it sends it
            if exact > 0.0:
                lock_time, energy, extension = track.release_time + exact, gear.kinetic_energy_at_lock, exact
            else:
                lock_time, energy, extension = now, track.last_transit_energy, None
            track.verdict = judge_gear(
                gear.gear_id,
                limits,
                track.release_time,
                lock_time,
                now,
                energy,
                track.peak_angular_velocity,
                track.peak_pressure,
                extension,
            )
        else:
            start = track.release_time if track.release_time is not None else track.commanded_at
            if start is not None and now - start > limits.max_extension_time:
                track.verdict = judge_gear(
                    gear.gear_id, limits, start, None, now, 0.0, track.peak_angular_velocity, track.peak_pressure
                )

    def _pending(self) -> dict[str, _Track]:
        """The released (or unobserved) gears no report has covered yet: the extension in progress. Gears released
        after a report (a partial release completed later, with no reset) make an extension of their own."""
        return {g: t for g, t in self._tracks.items() if (t.started or t.unobserved) and g not in self._reported}

    def _due(self, now: float) -> Report | None:
        pending = self._pending()
        if not pending:
            return None
        unobserved = [g for g, t in pending.items() if t.unobserved]
        if unobserved:
            self._reported |= set(pending)
            reason = f"joined after the release of {', '.join(unobserved)}, whose state does not say when it was"
            return Report(
                self._verdicts(pending),
                now,
                Outcome.NOT_JUDGED,
                reason,
                unobserved,
                release_time=_first_release(pending),
            )
        if all(t.verdict is not None for t in pending.values()):
            self._reported |= set(pending)
            releases = [t.release_time for t in pending.values() if t.release_time is not None]
            note = ""
            if self._joined is not None and releases and min(releases) < self._joined:
                note = (
                    f"monitor joined at {self._joined:.3f} s, {self._joined - min(releases):.3f} s after the release: "
                    "judged from the sim's own release time, peaks and lock"
                )
            return Report(self._verdicts(pending), now, note=note, release_time=_first_release(pending))
        return None

    @staticmethod
    def _verdicts(tracks: dict[str, _Track]) -> list[GearVerdict]:
        return [t.verdict for t in tracks.values() if t.verdict is not None]

    def _interrupted(self, at: float, reason: str) -> Report | None:
        """The report of an extension in progress that ``reason`` ends, or None when none was in progress."""
        pending = self._in_progress()
        if not pending:
            return None
        unjudged = [g for g, t in pending.items() if t.verdict is None]
        return Report(
            self._verdicts(pending), at, Outcome.INTERRUPTED, reason, unjudged, release_time=_first_release(pending)
        )

    def _in_progress(self) -> dict[str, _Track]:
        """The pending gears released and followed since their release."""
        return {g: t for g, t in self._pending().items() if t.started}

    def _since_release(self, t: float, what: str = "") -> str:
        """``", <what>N s after the release"``: how far into the extension in progress ``t`` (s) is, or "" with
        none (a realtime stamp is the wall clock's: its value alone tells a reader little)."""
        release = _first_release(self._in_progress())
        return "" if release is None else f", {what}{t - release:.3f} s after the release"

    def _start_over(self) -> None:
        self._tracks = {g: _Track() for g in GEAR_IDS}
        self._reported = set()


@dataclass
class GearIndicator:
    """Cockpit gear lights and messages from the gear *sensors* (what a crew sees), with the true angle as the
    position signal that a disagreement is judged against."""

    limits: dict[str, GearLimits] = field(default_factory=lambda: dict(DEFAULT_LIMITS))
    disagree_time: float = 2.0  # s a sensor may disagree with the position before GEAR DISAGREE
    _disagree_since: dict[str, float] = field(default_factory=dict)
    _waiting_since: dict[str, float] = field(default_factory=dict)  # released (commanded or moving), not down

    def command_release(self, time: float, gear_ids: list[str]) -> None:
        """The free-fall handle was pulled for ``gear_ids`` (empty = all) at ``time`` (s) (used for streams that
        do not say when a gear was released)."""
        for gear_id in gear_ids or GEAR_IDS:
            if gear_id in self.limits:
                self._waiting_since.setdefault(gear_id, time)

    def reset(self) -> None:
        """Forget pending releases (the rig was reset, or the sim restarted)."""
        self._waiting_since.clear()
        self._disagree_since.clear()

    def update(self, state: State) -> tuple[list[Light], list[str]]:
        """Lights (OFF/RED/GREEN per gear) and messages for this state."""
        now = stamp_of(state)
        says_releases = identity(state) is not None
        lights, messages = [], []
        disagree = not_down = False
        for gear in state.gears:
            gear_id = gear.gear_id
            if gear.downlock_sensor:
                light = Light.GREEN
            elif gear.uplock_sensor:
                light = Light.OFF
            else:
                light = Light.RED
            # sensor vs position: down but no downlock signal, or stowed but neither sensor, or a signal
            # that the position contradicts
            mismatch = (
                (gear.angle >= DOWNLOCK_ANGLE and not gear.downlock_sensor)
                or (
                    gear.angle <= UPLOCK_ANGLE
                    and not gear.uplock_sensor
                    and not gear.downlock_sensor
                    and gear.phase == Phase.UPLOCKED
                )
                or (gear.downlock_sensor and gear.angle < DOWNLOCK_ANGLE)
            )
            if mismatch:
                self._disagree_since.setdefault(gear_id, now)
                if now - self._disagree_since[gear_id] >= self.disagree_time:
                    disagree = True
                    light = Light.RED
            else:
                self._disagree_since.pop(gear_id, None)
            released = sim_release_time(gear)
            if gear.downlock_sensor or (says_releases and released is None):
                self._waiting_since.pop(gear_id, None)  # down, or the sim says it is not released
            elif released is not None:
                self._waiting_since.setdefault(gear_id, released)
            elif light == Light.RED and not gear.uplock_sensor:
                self._waiting_since.setdefault(gear_id, now)
            waiting = self._waiting_since.get(gear_id)
            if waiting is not None and now - waiting > self.limits[gear_id].max_extension_time:
                not_down = True
            lights.append(light)
        if disagree:
            messages.append(GEAR_DISAGREE)
        if not_down:
            messages.append(GEAR_NOT_DOWN)
        return lights, messages


def limits_status_values(limits: dict[str, GearLimits]) -> dict[str, str]:
    """The limits in force as the key/values of the LIMITS_STATUS diagnostics (``<gear>.<limit>``)."""
    return {f"{g}.{name}": repr(value) for g, lim in limits.items() for name, value in lim.as_dict().items()}


def limits_from_diagnostics(arrays: Iterable[State]) -> dict[str, GearLimits] | None:
    """The limits a monitor published in its diagnostics (the first LIMITS_STATUS found), or None."""
    for array in arrays:
        for status in array.status:
            if status.name == LIMITS_STATUS:
                values = {kv.key: float(kv.value) for kv in status.values}
                return {g: GearLimits(**{name: values[f"{g}.{name}"] for name in LIMIT_NAMES}) for g in GEAR_IDS}
    return None
