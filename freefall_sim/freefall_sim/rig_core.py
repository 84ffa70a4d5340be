"""The simulation node's logic without ROS: ticks, commands, faults, run-time parameter changes.

:class:`RigCore` owns one :class:`~freefall_sim.model.Simulation` and advances it one tick at a time. Commands
arrive as plain values (the node converts messages), are validated whole (a bad field rejects the whole
command with a reason naming it, and nothing changes), and are applied at the start of the next tick, so the
same commands at the same sim times give the same outputs in every mode. Faults act as the fault table of
:mod:`freefall_common.faults` says.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import InitVar, dataclass, field, replace
from typing import Any

from freefall_common import faults as fault_table
from freefall_common.flight import FlightCondition, FlightConditionError
from freefall_common.gears import GEAR_IDS, Phase, UnknownGear, gear_index
from freefall_sim.model import (
    FreefallSystem,
    GearFaults,
    GearOutputs,
    LockEvent,
    ParameterError,
    ParameterSet,
    Simulation,
)
from freefall_sim.model.params import FLIGHT_GROUP

# Parameters that may change while a gear is moving: the reservoir's fluid temperature can drift in flight.
RUNTIME_PARAMETERS = frozenset({"fluid.temperature"})


class CommandRejected(ValueError):
    """A command that changes nothing; the message names the field and what is allowed."""


@dataclass(frozen=True)
class Release:
    gear_ids: tuple[str, ...]


@dataclass(frozen=True)
class SetFlightCondition:
    flight: FlightCondition


@dataclass(frozen=True)
class InjectFault:
    fault: fault_table.Fault
    gear_id: str  # "" = every gear
    magnitude: float


@dataclass(frozen=True)
class SetParameters:
    params: ParameterSet
    changed: tuple[str, ...]


@dataclass(frozen=True)
class Reset:
    pass


Command = Release | SetFlightCondition | InjectFault | SetParameters | Reset


def validate_fault(gear_id: str, code: int, magnitude: float) -> InjectFault:
    """A FaultCommand's fields as a command, or CommandRejected naming the bad field."""
    try:
        return InjectFault(fault_table.validate_fault(gear_id, code, magnitude), gear_id, float(magnitude))
    except fault_table.FaultError as err:
        raise CommandRejected(str(err)) from None


def validate_flight_condition(message: object) -> SetFlightCondition:
    """A FlightCondition message as a command, or CommandRejected naming the bad field."""
    try:
        return SetFlightCondition(FlightCondition.of(message))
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
    initial_flight: InitVar[FlightCondition | None] = None  # default: the parameters' nominal one
    flight: FlightCondition = field(init=False)
    simulation: Simulation = field(init=False)
    faults: dict[str, GearFaults] = field(init=False)
    reservoir_loss: float = field(init=False, default=0.0)
    ticks: int = field(init=False, default=0)
    resets: int = field(init=False, default=0)  # resets applied since the start
    _pending: list[Command] = field(init=False, default_factory=list)
    _fault_codes: list[int] | None = field(init=False, default=None)  # active_faults(), until a command applies

    def __post_init__(self, initial_flight: FlightCondition | None) -> None:
        self.flight = initial_flight or self.params.nominal_flight()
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
            try:
                gear_index(gear_id)
            except UnknownGear as err:
                raise CommandRejected(f"gear_ids[{index}]: {err}") from None
        if len(set(wanted)) != len(wanted):
            raise CommandRejected(f"gear_ids {list(wanted)} names a gear twice")
        released = self._released_after_pending()
        twice = [g for g in wanted if released[g]]
        if twice:
            phases = self.phases()
            raise CommandRejected(
                f"gear_ids: {', '.join(twice)} already released (phase "
                f"{', '.join(phases[g].name for g in twice)}); reset first"
            )
        return Release(wanted)

    def validate_parameters(self, values: dict[str, object]) -> SetParameters:
        """A run-time change of model parameters, or CommandRejected saying why it is not physical now."""
        for key in values:
            if key.startswith(FLIGHT_GROUP + "."):
                raise CommandRejected(
                    f"{key}: the flight condition in force is commanded on "
                    "/freefall/cmd/flight_condition; the nominal one is read at start only"
                )
        structural = [k for k in values if k not in RUNTIME_PARAMETERS]
        if structural:
            released = [g for g, pulled in self._released_after_pending().items() if pulled]
            if released:
                raise CommandRejected(
                    f"{structural[0]} changes the rig's hardware: only while every gear is up-locked and none "
                    f"released ({', '.join(released)} released); call reset first"
                )
        try:
            params = self.params.with_values(values, "parameter", text=False)  # typed: a string is refused
            FreefallSystem(params, self.flight)  # cross-checks (geometry, inertia) before accepting
        except ParameterError as err:
            raise CommandRejected(str(err)) from None
        return SetParameters(params, tuple(values))

    def submit(self, command: Command) -> None:
        """Queue a validated command; it takes effect at the start of the next tick."""
        self._pending.append(command)

    def _released_after_pending(self) -> dict[str, bool]:
        """Whether each gear's handle will have been pulled once the queued commands apply."""
        released = {g: self.simulation.released(g) for g in GEAR_IDS}
        for command in self._pending:
            if isinstance(command, Release):
                released.update(dict.fromkeys(command.gear_ids, True))
            elif isinstance(command, Reset):
                released = dict.fromkeys(GEAR_IDS, False)
        return released

    # ----- time -----------------------------------------------------------------------------------
    def tick(self) -> TickResult:
        """Apply the queued commands, then advance one tick."""
        applied, self._pending = self._pending, []
        for command in applied:
            self._apply(command)
        if applied:
            self._fault_codes = None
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
        elif isinstance(command, InjectFault):
            self._apply_fault(command)
        elif isinstance(command, SetParameters):
            self._apply_parameters(command)
        elif isinstance(command, Reset):
            self.resets += 1
            sim.reset()
            self.faults = {g: GearFaults() for g in GEAR_IDS}
            self.reservoir_loss = 0.0

    def _apply_fault(self, command: InjectFault) -> None:
        sim, target = self.simulation, command.fault.target
        if target is fault_table.Target.RESERVOIR or (target is fault_table.Target.CLEAR and not command.gear_id):
            self.reservoir_loss = command.magnitude if target is fault_table.Target.RESERVOIR else 0.0
            sim.set_reservoir_pressure_fraction(1.0 - self.reservoir_loss)
        if target is fault_table.Target.RESERVOIR:
            return
        for gear_id in [command.gear_id] if command.gear_id else GEAR_IDS:
            self.faults[gear_id] = _faulted(self.faults[gear_id], command)
            sim.set_faults(gear_id, self.faults[gear_id])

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
        if self._fault_codes is None:
            self._fault_codes = self._faults_in_force()
        return list(self._fault_codes)

    def _faults_in_force(self) -> list[int]:
        healthy = GearFaults()
        codes = {
            f.code
            for f in fault_table.FAULTS
            if f.target is fault_table.Target.GEAR
            and any(getattr(g, f.state) != getattr(healthy, f.state) for g in self.faults.values())
        }
        if self.reservoir_loss > 0.0:
            codes |= {f.code for f in fault_table.FAULTS if f.target is fault_table.Target.RESERVOIR}
        return sorted(codes)


def _faulted(faults: GearFaults, command: InjectFault) -> GearFaults:
    """One gear's faults after ``command``: cleared, or the fault's field set (to its magnitude, or on)."""
    fault = command.fault
    if fault.target is fault_table.Target.CLEAR:
        return GearFaults()
    changes: dict[str, Any] = {fault.state: command.magnitude if fault.magnitude else True}
    return replace(faults, **changes)
