"""The simulation node's logic without ROS: ticks, commands, faults, run-time parameter changes.

:class:`RigCore` owns one :class:`~freefall_sim.model.Simulation` and advances it one tick at a time. Commands
arrive as plain values (the node converts messages), are validated whole (a bad field rejects the whole
command with a reason naming it, and nothing changes), and are applied at the start of the next tick, so the
same commands at the same sim times give the same outputs in every mode.

Faults (``FaultCommand`` codes) and what each does:

=========================  ==================================================================  ============
code                       effect                                                              magnitude
=========================  ==================================================================  ============
CLEAR_ALL (0)              clears the gear's faults (all gears and the reservoir if no gear)    ignored
UPLOCK_JAM (1)             the uplock stays shut: a release leaves the gear stowed             ignored
RESTRICTOR_CLOG (2)        both restrictors of the gear's actuator keep this area fraction     (0, 1]
ACTUATOR_LEAK (3)          internal and external seal leakage multiplied                       [1, 1e6]
FRICTION_INCREASE (4)      the gear's viscous friction multiplied (seized bearing, dragging)   [1, 100]
DOWNLOCK_SENSOR_FAIL (5)   the downlock proximity sensor reports false whatever the gear does  ignored
UPLOCK_SENSOR_FAIL (6)     the uplock proximity sensor reports false whatever the gear does    ignored
RESERVOIR_PRESSURE_LOSS (7) loses this fraction of the reservoir's pressurisation (no gear id)  [0, 1]
=========================  ==================================================================  ============
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

from freefall_sim.model import (
    FlightCondition,
    FlightConditionError,
    FreefallSystem,
    GearFaults,
    GearOutputs,
    LockEvent,
    ParameterError,
    ParameterSet,
    Phase,
    Simulation,
)
from freefall_sim.names import GEAR_IDS

CLEAR_ALL, UPLOCK_JAM, RESTRICTOR_CLOG, ACTUATOR_LEAK, FRICTION_INCREASE = 0, 1, 2, 3, 4
DOWNLOCK_SENSOR_FAIL, UPLOCK_SENSOR_FAIL, RESERVOIR_PRESSURE_LOSS = 5, 6, 7
FAULT_NAMES = {CLEAR_ALL: "CLEAR_ALL", UPLOCK_JAM: "UPLOCK_JAM", RESTRICTOR_CLOG: "RESTRICTOR_CLOG",
               ACTUATOR_LEAK: "ACTUATOR_LEAK", FRICTION_INCREASE: "FRICTION_INCREASE",
               DOWNLOCK_SENSOR_FAIL: "DOWNLOCK_SENSOR_FAIL", UPLOCK_SENSOR_FAIL: "UPLOCK_SENSOR_FAIL",
               RESERVOIR_PRESSURE_LOSS: "RESERVOIR_PRESSURE_LOSS"}
# Allowed magnitude (low, high, low inclusive) of the faults that use it.
MAGNITUDE_RANGES = {RESTRICTOR_CLOG: (0.0, 1.0, False), ACTUATOR_LEAK: (1.0, 1e6, True),
                    FRICTION_INCREASE: (1.0, 100.0, True), RESERVOIR_PRESSURE_LOSS: (0.0, 1.0, True)}
# Parameters that may change while a gear is moving: the reservoir's fluid temperature can drift in flight.
RUNTIME_PARAMETERS = frozenset({"fluid.temperature"})
FLIGHT_GROUP = "nominal_flight_condition."


class CommandRejected(ValueError):
    """A command that changes nothing; the message names the field and what is allowed."""


@dataclass(frozen=True)
class Release:
    gear_ids: tuple[str, ...]


@dataclass(frozen=True)
class SetFlightCondition:
    flight: FlightCondition


@dataclass(frozen=True)
class Fault:
    gear_id: str  # "" = every gear
    code: int
    magnitude: float


@dataclass(frozen=True)
class SetParameters:
    params: ParameterSet
    changed: tuple[str, ...]


@dataclass(frozen=True)
class Reset:
    pass


Command = Release | SetFlightCondition | Fault | SetParameters | Reset


def _check_gear_id(value: str, field_name: str) -> None:
    if value not in GEAR_IDS:
        raise CommandRejected(f"{field_name} {value!r} is not a gear id; allowed: {', '.join(GEAR_IDS)}")


def validate_fault(gear_id: str, code: int, magnitude: float) -> Fault:
    """A FaultCommand's fields as a :class:`Fault`, or CommandRejected naming the bad field."""
    if code not in FAULT_NAMES:
        raise CommandRejected(f"fault {code} is not a FaultCommand constant; allowed 0..7 "
                              f"({', '.join(f'{k}={v}' for k, v in FAULT_NAMES.items())})")
    if gear_id:
        _check_gear_id(gear_id, "gear_id")
    if code == RESERVOIR_PRESSURE_LOSS and gear_id:
        raise CommandRejected("gear_id must be empty for RESERVOIR_PRESSURE_LOSS (the reservoir is shared)")
    if not math.isfinite(magnitude):
        raise CommandRejected(f"magnitude {magnitude!r} is not finite")
    if code in MAGNITUDE_RANGES:
        low, high, low_inclusive = MAGNITUDE_RANGES[code]
        above_low = magnitude >= low if low_inclusive else magnitude > low
        if not (above_low and magnitude <= high):
            bracket = "[" if low_inclusive else "("
            raise CommandRejected(f"magnitude {magnitude:g} out of range for {FAULT_NAMES[code]}; allowed "
                                  f"{bracket}{low:g}, {high:g}]")
    return Fault(gear_id, code, float(magnitude))


def validate_flight_condition(values: dict[str, float]) -> SetFlightCondition:
    """A FlightCondition message's fields as a command, or CommandRejected naming the bad field."""
    try:
        return SetFlightCondition(FlightCondition(**values))
    except FlightConditionError as err:
        raise CommandRejected(str(err)) from None


@dataclass
class TickResult:
    """What one tick produced."""

    time: float  # s, sim time at the end of the tick
    locks: list[LockEvent]
    applied: list[Command]


@dataclass
class RigCore:
    """The rig's simulation, advanced tick by tick."""

    params: ParameterSet
    tick_period: float  # s
    flight: FlightCondition | None = None
    simulation: Simulation = field(init=False)
    faults: dict[str, GearFaults] = field(init=False)
    reservoir_loss: float = field(init=False, default=0.0)
    ticks: int = field(init=False, default=0)
    _pending: list[Command] = field(init=False, default_factory=list)

    def __post_init__(self) -> None:
        if self.flight is None:
            self.flight = FlightCondition.nominal(self.params)
        self.faults = {g: GearFaults() for g in GEAR_IDS}
        self.simulation = Simulation(FreefallSystem(self.params, self.flight))

    @property
    def time(self) -> float:
        """Sim time (s) since the node started."""
        return self.simulation.t

    def phases(self) -> dict[str, Phase]:
        """Each gear's mechanical phase now."""
        return {g: gear.phase for g, gear in zip(GEAR_IDS, self.simulation.system.gears)}

    # ----- commands -------------------------------------------------------------------------------
    def validate_release(self, gear_ids: Sequence[str]) -> Release:
        """A release of ``gear_ids`` (empty = all), or CommandRejected (unknown or already released gear)."""
        wanted = tuple(gear_ids) or GEAR_IDS
        for index, gear_id in enumerate(wanted):
            _check_gear_id(gear_id, f"gear_ids[{index}]")
        if len(set(wanted)) != len(wanted):
            raise CommandRejected(f"gear_ids {list(wanted)} names a gear twice")
        phases = self._phases_after_pending()
        moved = [g for g in wanted if phases[g] is not Phase.UPLOCKED]
        if moved:
            raise CommandRejected(f"gear_ids: {', '.join(moved)} already released (phase "
                                  f"{', '.join(phases[g].name for g in moved)}); reset first")
        return Release(wanted)

    def validate_parameters(self, values: dict[str, object]) -> SetParameters:
        """A run-time change of model parameters, or CommandRejected saying why it is not physical now."""
        for key in values:
            if key.startswith(FLIGHT_GROUP):
                raise CommandRejected(f"{key}: the flight condition in force is commanded on "
                                      "/freefall/cmd/flight_condition; the nominal one is read at start only")
        structural = [k for k in values if k not in RUNTIME_PARAMETERS]
        if structural:
            moving = [g for g, phase in self._phases_after_pending().items() if phase is not Phase.UPLOCKED]
            if moving:
                raise CommandRejected(f"{structural[0]} changes the rig's hardware: only while every gear is "
                                      f"up-locked ({', '.join(moving)} not); call reset first")
        try:
            params = self.params.with_values(values, "parameter")
            FreefallSystem(params, self.flight)  # cross-checks (geometry, inertia) before accepting
        except ParameterError as err:
            raise CommandRejected(str(err)) from None
        return SetParameters(params, tuple(values))

    def submit(self, command: Command) -> None:
        """Queue a validated command; it takes effect at the start of the next tick."""
        self._pending.append(command)

    def _phases_after_pending(self) -> dict[str, Phase]:
        phases = self.phases()
        for command in self._pending:
            if isinstance(command, Release):
                for gear_id in command.gear_ids:
                    if not self._jammed(gear_id):
                        phases[gear_id] = Phase.IN_TRANSIT
            elif isinstance(command, Reset):
                phases = {g: Phase.UPLOCKED for g in GEAR_IDS}
        return phases

    def _jammed(self, gear_id: str) -> bool:
        return self.faults[gear_id].uplock_jammed or any(
            isinstance(c, Fault) and c.code == UPLOCK_JAM and c.gear_id in ("", gear_id) for c in self._pending)

    # ----- time -----------------------------------------------------------------------------------
    def tick(self) -> TickResult:
        """Apply the queued commands, then advance one tick."""
        applied, self._pending = self._pending, []
        for command in applied:
            self._apply(command)
        self.ticks += 1
        locks = self.simulation.advance_to(self.ticks * self.tick_period)
        return TickResult(self.simulation.t, locks, applied)

    def _apply(self, command: Command) -> None:
        sim = self.simulation
        if isinstance(command, Release):
            sim.release(command.gear_ids)
        elif isinstance(command, SetFlightCondition):
            self.flight = command.flight
            sim.set_flight_condition(command.flight)
        elif isinstance(command, Fault):
            self._apply_fault(command)
        elif isinstance(command, SetParameters):
            self._apply_parameters(command)
        elif isinstance(command, Reset):
            sim.reset()
            self.faults = {g: GearFaults() for g in GEAR_IDS}
            self.reservoir_loss = 0.0

    def _apply_fault(self, fault: Fault) -> None:
        sim = self.simulation
        if fault.code == RESERVOIR_PRESSURE_LOSS:
            self.reservoir_loss = fault.magnitude
            sim.set_reservoir_pressure_fraction(1.0 - fault.magnitude)
            return
        if fault.code == CLEAR_ALL and not fault.gear_id:
            self.reservoir_loss = 0.0
            sim.set_reservoir_pressure_fraction(1.0)
        for gear_id in ([fault.gear_id] if fault.gear_id else GEAR_IDS):
            current = self.faults[gear_id]
            updated = {
                CLEAR_ALL: lambda f: GearFaults(),
                UPLOCK_JAM: lambda f: replace(f, uplock_jammed=True),
                RESTRICTOR_CLOG: lambda f: replace(f, restrictor_area_fraction=fault.magnitude),
                ACTUATOR_LEAK: lambda f: replace(f, leakage_multiplier=fault.magnitude),
                FRICTION_INCREASE: lambda f: replace(f, friction_multiplier=fault.magnitude),
                DOWNLOCK_SENSOR_FAIL: lambda f: replace(f, downlock_sensor_failed=True),
                UPLOCK_SENSOR_FAIL: lambda f: replace(f, uplock_sensor_failed=True),
            }[fault.code](current)
            self.faults[gear_id] = updated
            sim.set_faults(gear_id, updated)

    def _apply_parameters(self, command: SetParameters) -> None:
        if set(command.changed) <= RUNTIME_PARAMETERS:
            self.params = command.params
            self.simulation.set_fluid_temperature(command.params.number("fluid.temperature"))
            return
        # Hardware change with every gear up-locked: a new system at the same time, faults kept.
        old = self.simulation
        self.params = command.params
        self.simulation = Simulation(FreefallSystem(command.params, self.flight), start_time=old.t)
        for gear_id, faults in self.faults.items():
            if faults.any():
                self.simulation.set_faults(gear_id, faults)
        if self.reservoir_loss:
            self.simulation.set_reservoir_pressure_fraction(1.0 - self.reservoir_loss)

    # ----- outputs --------------------------------------------------------------------------------
    def outputs(self) -> list[GearOutputs]:
        """Every gear now, in gear order (true values; sensors as their faults make them)."""
        return self.simulation.outputs()

    def active_faults(self) -> list[int]:
        """FaultCommand codes in force on any gear (sorted, each once)."""
        codes = set()
        for faults in self.faults.values():
            if faults.uplock_jammed:
                codes.add(UPLOCK_JAM)
            if faults.restrictor_area_fraction < 1.0:
                codes.add(RESTRICTOR_CLOG)
            if faults.leakage_multiplier > 1.0:
                codes.add(ACTUATOR_LEAK)
            if faults.friction_multiplier > 1.0:
                codes.add(FRICTION_INCREASE)
            if faults.downlock_sensor_failed:
                codes.add(DOWNLOCK_SENSOR_FAIL)
            if faults.uplock_sensor_failed:
                codes.add(UPLOCK_SENSOR_FAIL)
        if self.reservoir_loss > 0.0:
            codes.add(RESERVOIR_PRESSURE_LOSS)
        return sorted(codes)
