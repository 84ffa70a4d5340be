"""The free-fall system: three gears and their actuators on the gravity-extension circuit, as one ODE.

Circuit (docs/model.md draws it). Pulling the free-fall handle opens the uplocks and sets the free-fall valve,
which connects both lines of every actuator to the return manifold; one return line joins the manifold to the
reservoir, held at P_R by its pressurisation (the model's boundary condition). Each actuator has its own
extend line (restrictor 1 at the actuator port) and retract line (restrictor 2), each with its own port in
the valve; the three gears share only the manifold and the return line. As a gear falls, its retract
chamber is squeezed and pushes fluid through restrictor 2 and the retract line into the manifold, while its
extend chamber grows and draws fluid from the manifold through the extend line and restrictor 1. The draw is
driven only by the few bar of P_R, so a fast gear or cold fluid can starve the extend chamber: it then
cavitates (a flag in the state) rather than drop below the floor.

State vector: per gear (in GEAR_IDS order) the 11 values of ``GEAR_STATES``, then the manifold's stored volume
and the return-line flow. Energy terms are integrated with the state so the audit uses the solver's own
accuracy.

The right-hand side is compiled (:func:`rig_rhs`): it composes the elements' kernels over a flat constants
array that :meth:`FreefallSystem.pack` fills from the bound elements, the inputs and the gears' phases.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from freefall_common.flight import FlightCondition
from freefall_common.gears import BY_ID, DOWNLOCK_ANGLE, EXTENDED_ANGLE, GEAR_IDS, Phase
from freefall_sim.model.actuator import (
    ACTUATOR_EXTEND_AREA,
    ACTUATOR_RETRACT_AREA,
    ACTUATOR_SIZE,
    Actuator,
    actuator_chamber_volumes,
    actuator_force,
    actuator_leakages,
    actuator_stroke_and_rate,
)
from freefall_sim.model.aero import DRAG_SIZE, NoseGearDrag, nose_drag_torque
from freefall_sim.model.atmosphere import isa
from freefall_sim.model.fluid import Fluid, FluidState, effective_bulk_modulus, wall_bulk_modulus
from freefall_sim.model.gear import (
    BODY_INERTIA,
    BODY_SIZE,
    GearBody,
    gear_friction,
    gear_lock_spring,
    gear_weight_torque,
)
from freefall_sim.model.hydraulics import (
    CAVITATION_KNEE,
    LINE_SIZE,
    Line,
    Storage,
    line_flow_rate_of_change,
    storage_pressure,
)
from freefall_sim.model.jit import allocating_kernel, kernel
from freefall_sim.model.orifice import Orifice
from freefall_sim.model.params import ParameterError, ParameterSet
from freefall_sim.model.tube import TUBE_SIZE, Tube, tube_friction_and_inertance
from freefall_sim.model.valves import REFILL_SIZE, RefillValve, Restriction, refill_flow

GEAR_STATES = (
    "angle",
    "angular_velocity",
    "extend_chamber",
    "retract_chamber",
    "extend_line_flow",
    "retract_line_flow",
    "weight_work",
    "drag_work",
    "actuator_work",
    "lock_spring_work",
    "friction_loss",
)
(ANGLE, OMEGA, EXT, RET, Q_EXT, Q_RET, W_WEIGHT, W_DRAG, W_ACT, W_SPRING, W_FRIC) = range(len(GEAR_STATES))
ENERGY_STATES = {
    "weight_work": W_WEIGHT,
    "drag_work": W_DRAG,
    "actuator_work": W_ACT,
    "lock_spring_work": W_SPRING,
    "friction_loss": W_FRIC,
}  # audit term -> state index
GEAR_SIZE = len(GEAR_STATES)
MANIFOLD = GEAR_SIZE * len(GEAR_IDS)
Q_RETURN = MANIFOLD + 1
STATE_SIZE = Q_RETURN + 1
N_GEARS = len(GEAR_IDS)

# The constants array the compiled right-hand side reads (FreefallSystem.pack builds it): the rig's inputs,
# then one block per gear made of the element blocks laid out by each element module.
(
    C_GRAVITY,
    C_LOAD_FACTOR,
    C_ROLL,
    C_PITCH,
    C_ANGLE_OF_ATTACK,
    C_DYNAMIC_PRESSURE,
    C_AMBIENT_PRESSURE,
    C_RESERVOIR_PRESSURE,
    C_MANIFOLD_BULK_MODULUS,
    C_CAVITATION_PRESSURE,
    C_MANIFOLD_VOLUME,
    C_PRESSURE_KNEE,
    C_HYDRAULICS,
    C_AERO,
    C_RETURN_TUBE,
) = range(15)
C_GEARS = C_RETURN_TUBE + TUBE_SIZE  # first gear block
(G_PHASE, G_LOCKED_STROKE, G_FRICTION_MULTIPLIER, G_LEAKAGE_MULTIPLIER, G_HAS_DRAG, G_CHAMBER_BULK_MODULUS, G_BODY) = (
    range(7)
)
G_ACTUATOR = G_BODY + BODY_SIZE
G_EXTEND_LINE = G_ACTUATOR + ACTUATOR_SIZE
G_RETRACT_LINE = G_EXTEND_LINE + LINE_SIZE
G_REFILL = G_RETRACT_LINE + LINE_SIZE
G_DRAG = G_REFILL + REFILL_SIZE
GEAR_BLOCK = G_DRAG + DRAG_SIZE
CONSTANTS_SIZE = C_GEARS + GEAR_BLOCK * len(GEAR_IDS)


_IN_TRANSIT, _DOWNLOCKED = float(Phase.IN_TRANSIT), float(Phase.DOWNLOCKED)  # as G_PHASE stores them


@dataclass
class GearFaults:
    """Failures acting on one gear; each gear fault of :data:`freefall_common.faults.FAULTS` sets one field
    (its ``state``). The defaults are a healthy gear."""

    uplock_jammed: bool = False
    restrictor_area_fraction: float = 1.0  # both restriction blocks (every path) keep this fraction of area
    leakage_multiplier: float = 1.0  # on the actuator's internal and external leakage coefficients
    friction_multiplier: float = 1.0  # on the gear's viscous friction
    downlock_sensor_failed: bool = False  # reports "not locked" whatever the gear does
    uplock_sensor_failed: bool = False  # reports "not up-locked" whatever the gear does

    def any(self) -> bool:
        """True when anything differs from a healthy gear."""
        return self != GearFaults()


@dataclass
class GearModel:
    """One gear with its actuator, lines, refill valve and (nose only) drag."""

    body: GearBody
    actuator: Actuator
    extend_line: Line
    retract_line: Line
    refill: RefillValve  # manifold -> extend chamber (diameter 0: none)
    drag: NoseGearDrag | None  # the gear's parameters give a drag build-up (the nose gear's)
    chamber_storage: Storage = field(init=False)
    phase: Phase = Phase.UPLOCKED
    locked_stroke: float = 0.0  # stroke held by the lock (the lock, not the actuator, travels 89 -> 90 deg)
    faults: GearFaults = field(default_factory=GearFaults)


class GearOutputs(NamedTuple):
    """What one gear looks like at an instant (true values; sensors apply faults). A named tuple: the sim
    builds three a tick, and a frozen dataclass's constructor took 5 us of a gear's 11."""

    phase: Phase
    angle: float  # rad
    angular_velocity: float  # rad/s
    kinetic_energy: float  # J
    actuator_stroke: float  # m
    actuator_force: float  # N
    actuator_torque: float  # N m on the gear, + toward extension
    extend_chamber_pressure: float  # Pa abs
    retract_chamber_pressure: float  # Pa abs
    extend_line_flow: float  # m^3/s, + into the actuator
    retract_line_flow: float  # m^3/s, + into the actuator
    cavitating: bool
    uplock_sensor: bool
    downlock_sensor: bool


def _restriction(params: ParameterSet, prefix: str, which: str) -> Restriction:
    """The restrictor of a gear's ``which`` (extend/retract) line and its parallel path."""
    key = f"{prefix}.restrictor_{which}"
    kind = params.value(f"{key}_discharge")
    length = params.number(f"{key}_length") if kind == "length_dependent" else 0.0
    return Restriction(
        Orifice(params.number(f"{key}_diameter"), length),
        topology=str(params.value(f"{key}_topology")),
        parallel=Orifice(params.number(f"{key}_parallel_diameter")),
        free_direction=str(params.value(f"{key}_free_direction")),
        snubber_angle=params.number(f"{key}_snubber_angle"),
        cracking_pressure=params.number("free_fall_valve.check_cracking_pressure"),
        full_open_pressure=params.number("free_fall_valve.check_full_open_pressure"),
    )


def _tube(params: ParameterSet, prefix: str) -> Tube:
    """The tube whose keys start with ``prefix`` (``group.`` or ``group.name_``)."""
    return Tube(
        params.number(f"{prefix}length"),
        params.number(f"{prefix}inner_diameter"),
        params.number(f"{prefix}wall_thickness"),
        params.number("tubing.youngs_modulus"),
        params.number("tubing.poisson_ratio"),
    )


def build_gear(params: ParameterSet, gear_id: str) -> GearModel:
    """A gear from the parameter set."""
    p = params.numbers(gear_id)
    gear = BY_ID[gear_id]
    body = GearBody(
        gear_id,
        gear.swing,
        gear.side,
        p["mass"],
        p["cg_distance"],
        p["moment_of_inertia"],
        p["length"],
        p["viscous_friction"],
        p["coulomb_friction"],
        p["lock_spring_torque"],
        p["lock_spring_engage_angle"],
    )
    if body.moment_of_inertia < body.mass * body.cg_distance**2:
        raise ParameterError(
            f"{gear_id}.moment_of_inertia ({body.moment_of_inertia:g} kg m^2) is less than "
            f"mass * cg_distance^2 ({body.mass * body.cg_distance**2:g}): not a rigid body"
        )
    actuator = Actuator(
        gear_id,
        p["actuator_bore"],
        p["actuator_rod_diameter"],
        p["actuator_dead_volume"],
        p["actuator_barrel_wall_thickness"],
        p["actuator_internal_leakage"],
        p["actuator_external_leakage"],
        p["actuator_gear_attachment_radius"],
        p["actuator_gear_attachment_angle"],
        p["actuator_structure_x"],
        p["actuator_structure_y"],
    )
    port = params.number("free_fall_valve.port_diameter")
    lines = [
        Line(_restriction(params, gear_id, which), _tube(params, f"{gear_id}.{which}_line_"), Orifice(port))
        for which in ("extend", "retract")
    ]
    cracking, full_open = (params.number(f"free_fall_valve.check_{k}_pressure") for k in ("cracking", "full_open"))
    if not cracking < full_open:
        raise ParameterError(
            f"free_fall_valve.check_cracking_pressure ({cracking:g} Pa) must be below "
            f"free_fall_valve.check_full_open_pressure ({full_open:g} Pa)"
        )
    refill = RefillValve(p["refill_valve_diameter"], cracking, full_open)
    drag = None
    if "drag_wheel_count" in p:
        a1, a2 = p["drag_exposure_start_angle"], p["drag_wheels_out_angle"]
        if not a1 < a2:
            raise ParameterError(
                f"{gear_id}.drag_exposure_start_angle ({a1:g} rad) must be below "
                f"{gear_id}.drag_wheels_out_angle ({a2:g} rad)"
            )
        drag = NoseGearDrag(
            body.length,
            int(p["drag_wheel_count"]),
            p["drag_wheel_diameter"],
            p["drag_wheel_width"],
            p["drag_wheel_coefficient"],
            p["drag_cylinder_length"],
            p["drag_cylinder_diameter"],
            p["drag_cylinder_coefficient"],
            p["drag_rectangle_length"],
            p["drag_rectangle_width"],
            p["drag_rectangle_coefficient"],
            a1,
            a2,
        )
    return GearModel(body, actuator, lines[0], lines[1], refill, drag)


def cross_check(params: ParameterSet) -> None:
    """Refuse a parameter set whose values contradict each other (a rod wider than its bore, an inertia below
    m a^2, an actuator near toggle, ...): ParameterError naming the keys. Every value alone is checked on load."""
    FreefallSystem(params, params.nominal_flight())


class FreefallSystem:
    """The ODE of the whole rig for one parameter set; inputs (flight condition, faults) can change between
    integrations. ``hydraulics=False`` or ``aero=False`` remove those torques (limit cases for tests)."""

    def __init__(
        self, params: ParameterSet, flight: FlightCondition, *, hydraulics: bool = True, aero: bool = True
    ) -> None:
        self.params = params
        self.hydraulics = hydraulics
        self.aero = aero
        self.gravity = params.number("environment.gravity")
        self.fluid_model = Fluid(
            str(params.value("fluid.name")),
            params.number("fluid.viscosity_walther_a"),
            params.number("fluid.viscosity_walther_b"),
            params.number("fluid.viscosity_walther_c"),
            params.number("fluid.density_reference"),
            params.number("fluid.density_reference_temperature"),
            params.number("fluid.density_temperature_slope"),
            params.number("fluid.bulk_modulus"),
            params.number("fluid.cavitation_pressure"),
        )
        self.pressure_knee = CAVITATION_KNEE if params.value("fluid.pressure_floor") == "cavitation" else 0.0
        self.nominal_reservoir_pressure = params.number("reservoir.pressure")
        self.reservoir_pressure_fraction = 1.0  # of the pressurisation above ambient (fault)
        self.gears = [build_gear(params, gear_id) for gear_id in GEAR_IDS]
        self.return_line = _tube(params, "return_line.")
        self.manifold_volume_extra = params.number("free_fall_valve.internal_volume")
        self.set_fluid_temperature(params.number("fluid.temperature"))
        self.set_flight_condition(flight)

    # ----- inputs ---------------------------------------------------------------------------------
    def set_fluid_temperature(self, temperature: float) -> None:
        """Bind every element to the fluid at ``temperature`` (degC)."""
        self.fluid: FluidState = self.fluid_model.at(temperature)
        fluid = self.fluid
        for gear in self.gears:
            for line in (gear.extend_line, gear.retract_line):
                line.restriction.set_area_fraction(gear.faults.restrictor_area_fraction)
                line.bind(fluid)
            gear.refill.bind(fluid)
            act = gear.actuator
            gear.chamber_storage = Storage(
                effective_bulk_modulus(
                    fluid.bulk_modulus,
                    wall_bulk_modulus(
                        act.bore,
                        act.barrel_wall_thickness,
                        self.params.number("tubing.youngs_modulus"),
                        self.params.number("tubing.poisson_ratio"),
                    ),
                ),
                fluid.cavitation_pressure,
                self.pressure_knee,
            )
        self.return_line.bind(fluid)
        # The manifold lumps the valve body (liquid bulk modulus: a thick casting), the return line and every
        # line's tube compliance; its effective modulus keeps the sum of the compliances V/beta (Eq. 1).
        tubes = [self.return_line] + [
            line.tube for gear in self.gears for line in (gear.extend_line, gear.retract_line)
        ]
        self.manifold_volume = self.manifold_volume_extra + sum(tube.volume for tube in tubes)
        compliance = self.manifold_volume_extra / fluid.bulk_modulus + sum(tube.compliance for tube in tubes)
        self.manifold_storage = Storage(
            self.manifold_volume / compliance, fluid.cavitation_pressure, self.pressure_knee
        )

    def set_flight_condition(self, flight: FlightCondition) -> None:
        """Flight condition in force from now on."""
        self.flight = flight
        _, self.ambient_pressure, self.air_density = isa(flight.pressure_altitude)
        self.dynamic_pressure = 0.5 * self.air_density * flight.true_airspeed**2
        self._update_reservoir()

    def set_reservoir_pressure_fraction(self, fraction: float) -> None:
        """Keep ``fraction`` (0..1) of the reservoir's pressurisation above ambient (1 = healthy)."""
        self.reservoir_pressure_fraction = fraction
        self._update_reservoir()

    def _update_reservoir(self) -> None:
        healthy = self.nominal_reservoir_pressure
        self.reservoir_pressure = self.ambient_pressure + self.reservoir_pressure_fraction * max(
            healthy - self.ambient_pressure, 0.0
        )

    def apply_faults(self) -> None:
        """Re-bind the elements after a change of any gear's faults."""
        self.set_fluid_temperature(self.fluid.temperature)

    # ----- state ----------------------------------------------------------------------------------
    def initial_state(self) -> np.ndarray:
        """All gears up-locked at rest; every volume at the reservoir pressure."""
        y = np.zeros(STATE_SIZE)
        pressure = self.reservoir_pressure
        for i, gear in enumerate(self.gears):
            base = i * GEAR_SIZE
            v_ext, v_ret = gear.actuator.chamber_volumes(0.0)
            y[base + EXT] = gear.chamber_storage.stored_at(pressure, v_ext)
            y[base + RET] = gear.chamber_storage.stored_at(pressure, v_ret)
            gear.phase = Phase.UPLOCKED
            gear.locked_stroke = 0.0
        y[MANIFOLD] = self.manifold_storage.stored_at(pressure, self.manifold_volume)
        return y

    def pack(self) -> np.ndarray:
        """The constants array of the compiled right-hand side for the inputs and phases in force now."""
        c = np.zeros(CONSTANTS_SIZE)
        flight = self.flight
        c[:C_RETURN_TUBE] = (
            self.gravity,
            flight.normal_load_factor,
            flight.roll,
            flight.pitch,
            flight.angle_of_attack,
            self.dynamic_pressure,
            self.ambient_pressure,
            self.reservoir_pressure,
            self.manifold_storage.bulk_modulus,
            self.fluid.cavitation_pressure,
            self.manifold_volume,
            self.pressure_knee,
            self.hydraulics,
            self.aero,
        )
        c[C_RETURN_TUBE:C_GEARS] = self.return_line.constants
        for i, gear in enumerate(self.gears):
            g = C_GEARS + i * GEAR_BLOCK
            c[g : g + G_BODY] = (
                gear.phase,
                gear.locked_stroke,
                gear.faults.friction_multiplier,
                gear.faults.leakage_multiplier,
                gear.drag is not None,
                gear.chamber_storage.bulk_modulus,
            )
            c[g + G_BODY : g + G_ACTUATOR] = gear.body.constants
            c[g + G_ACTUATOR : g + G_EXTEND_LINE] = gear.actuator.constants
            c[g + G_EXTEND_LINE : g + G_RETRACT_LINE] = gear.extend_line.constants
            c[g + G_RETRACT_LINE : g + G_REFILL] = gear.retract_line.constants
            c[g + G_REFILL : g + G_DRAG] = gear.refill.constants
            if gear.drag is not None:
                c[g + G_DRAG : g + GEAR_BLOCK] = gear.drag.constants
        return c

    # ----- dynamics -------------------------------------------------------------------------------
    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        """dy/dt of the whole rig (packs the constants on every call: integrators use :func:`rig_rhs`)."""
        return rig_rhs(t, np.asarray(y, dtype=float), self.pack())

    # ----- outputs --------------------------------------------------------------------------------
    def outputs(self, y: np.ndarray, constants: np.ndarray | None = None) -> list[GearOutputs]:
        """Every gear's observable state in ``y``, in gear order (true values, and sensors as their faults make
        them); ``constants`` is :meth:`pack` of the inputs and phases in force (packed here when not given)."""
        constants = self.pack() if constants is None else constants
        y = np.asarray(y, dtype=float)
        readings = np.empty((N_GEARS, READINGS))
        gear_readings(y, constants, readings)  # one call for the three gears: a kernel call costs ~1 us
        # Python floats: numpy scalars are slow to index and multiply
        states = y[: N_GEARS * GEAR_SIZE].reshape(N_GEARS, GEAR_SIZE).tolist()
        return [self._gear_outputs(g, s, r) for g, s, r in zip(self.gears, states, readings.tolist())]

    @staticmethod
    def _gear_outputs(gear: GearModel, own: list[float], reading: list[float]) -> GearOutputs:
        """One gear's outputs from its part of the state (``own``) and its :func:`gear_readings` row."""
        stroke, ds_dalpha, p_ext, p_ret, force = reading
        omega = own[OMEGA]
        phase = gear.phase
        if phase is not Phase.IN_TRANSIT:  # held by a lock: exactly there and at rest (no interpolation noise)
            omega, angle = 0.0, EXTENDED_ANGLE if phase is Phase.DOWNLOCKED else 0.0
        else:
            angle = own[ANGLE]
        return GearOutputs(
            phase=phase,
            angle=angle,
            angular_velocity=omega,
            kinetic_energy=0.5 * gear.body.moment_of_inertia * omega * omega,
            actuator_stroke=stroke,
            actuator_force=force,
            actuator_torque=force * ds_dalpha,
            extend_chamber_pressure=p_ext,
            retract_chamber_pressure=p_ret,
            extend_line_flow=-own[Q_EXT],
            retract_line_flow=-own[Q_RET],
            cavitating=own[EXT] < 0.0 or own[RET] < 0.0,
            uplock_sensor=phase is Phase.UPLOCKED and not gear.faults.uplock_sensor_failed,
            downlock_sensor=phase is Phase.DOWNLOCKED and not gear.faults.downlock_sensor_failed,
        )

    def lock(self, y: np.ndarray, index: int) -> None:
        """Engage gear ``index``'s down-lock in state ``y`` (in place): held at pi/2, at rest."""
        gear = self.gears[index]
        b = index * GEAR_SIZE
        gear.locked_stroke = gear.actuator.stroke_and_rate(y[b + ANGLE])[0]
        gear.phase = Phase.DOWNLOCKED
        y[b + ANGLE] = EXTENDED_ANGLE
        y[b + OMEGA] = 0.0

    def lock_margin(self, y: np.ndarray, index: int) -> float:
        """Angle (rad) left before the down-lock engages (event function; crosses zero at the lock)."""
        return lock_margin(y, index)


@kernel
def lock_margin(y: np.ndarray, index: int) -> float:
    """Angle (rad) gear ``index`` has left before its down-lock engages: crosses zero at the lock."""
    return DOWNLOCK_ANGLE - y[index * GEAR_SIZE + ANGLE]


@kernel
def lock_reached(y: np.ndarray, c: np.ndarray) -> bool:
    """Whether some gear in transit (the constants ``c`` give the phases) is at or past its down-lock at ``y``."""
    for i in range(N_GEARS):
        if c[C_GEARS + i * GEAR_BLOCK + G_PHASE] == _IN_TRANSIT and lock_margin(y, i) <= 0.0:
            return True
    return False


@kernel
def gear_hydraulic_state(y: np.ndarray, c: np.ndarray, index: int) -> tuple[float, float, float, float]:
    """Stroke (m), ds/dalpha (m/rad), extend and retract chamber pressures (Pa abs) of gear ``index``.

    The stroke follows the gear's angle while it moves; a down-locked gear holds the stroke it locked at
    (the lock, not the actuator, travels the last degree)."""
    g = C_GEARS + index * GEAR_BLOCK
    if c[g + G_PHASE] == _DOWNLOCKED:
        stroke, ds_dalpha = c[g + G_LOCKED_STROKE], 0.0
    else:
        stroke, ds_dalpha = actuator_stroke_and_rate(y[index * GEAR_SIZE + ANGLE], c, g + G_ACTUATOR)
    v_ext, v_ret = actuator_chamber_volumes(stroke, c, g + G_ACTUATOR)
    bulk, floor, knee = c[g + G_CHAMBER_BULK_MODULUS], c[C_CAVITATION_PRESSURE], c[C_PRESSURE_KNEE]
    return (
        stroke,
        ds_dalpha,
        storage_pressure(y[index * GEAR_SIZE + EXT], v_ext, bulk, floor, knee),
        storage_pressure(y[index * GEAR_SIZE + RET], v_ret, bulk, floor, knee),
    )


READINGS = 5  # columns of a gear_readings row


@kernel
def gear_readings(y: np.ndarray, c: np.ndarray, readings: np.ndarray) -> None:
    """Row i of ``readings`` (N_GEARS x READINGS): gear i's stroke (m), ds/dalpha (m/rad), extend and retract
    chamber pressures (Pa abs) and hydraulic actuator force (N, Eq. 21; 0 without hydraulics)."""
    hydraulics = c[C_HYDRAULICS] != 0.0
    for i in range(N_GEARS):
        stroke, ds_dalpha, p_ext, p_ret = gear_hydraulic_state(y, c, i)
        readings[i, 0], readings[i, 1], readings[i, 2], readings[i, 3] = stroke, ds_dalpha, p_ext, p_ret
        actuator = C_GEARS + i * GEAR_BLOCK + G_ACTUATOR
        readings[i, 4] = actuator_force(p_ext, p_ret, c, actuator) if hydraulics else 0.0


@kernel
def moving_gear_peaks(y: np.ndarray, c: np.ndarray, peaks: np.ndarray) -> None:
    """Raise ``peaks[i]`` (|omega| rad/s, highest chamber pressure Pa) to gear i's values at ``y``, for every gear in
    transit (the constants ``c`` give the phases)."""
    for i in range(N_GEARS):
        if c[C_GEARS + i * GEAR_BLOCK + G_PHASE] != _IN_TRANSIT:
            continue
        _, _, p_ext, p_ret = gear_hydraulic_state(y, c, i)
        peaks[i, 0] = max(peaks[i, 0], abs(y[i * GEAR_SIZE + OMEGA]))
        peaks[i, 1] = max(peaks[i, 1], p_ext, p_ret)


@allocating_kernel
def rig_rhs(t: float, y: np.ndarray, c: np.ndarray) -> np.ndarray:
    """dy/dt of the whole rig at state ``y`` for the constants ``c`` (FreefallSystem.pack)."""
    dy = np.empty(STATE_SIZE)
    rig_rhs_into(t, y, c, dy)
    return dy


@kernel
def rig_rhs_into(t: float, y: np.ndarray, c: np.ndarray, dy: np.ndarray) -> None:
    """:func:`rig_rhs` written into ``dy`` (the integrator's inner loops allocate nothing)."""
    dy[:] = 0.0
    hydraulics = c[C_HYDRAULICS] != 0.0
    p_manifold = storage_pressure(
        y[MANIFOLD], c[C_MANIFOLD_VOLUME], c[C_MANIFOLD_BULK_MODULUS], c[C_CAVITATION_PRESSURE], c[C_PRESSURE_KNEE]
    )
    manifold_inflow = 0.0
    for i in range(N_GEARS):
        b = i * GEAR_SIZE
        g = C_GEARS + i * GEAR_BLOCK
        alpha, omega = y[b + ANGLE], y[b + OMEGA]
        moving = c[g + G_PHASE] == _IN_TRANSIT
        _, ds_dalpha, p_ext, p_ret = gear_hydraulic_state(y, c, i)
        if hydraulics:
            stroke_rate = ds_dalpha * omega if moving else 0.0
            q_ext, q_ret = y[b + Q_EXT], y[b + Q_RET]  # positive out of the actuator
            internal, out_ext, out_ret = actuator_leakages(
                p_ext, p_ret, c[C_AMBIENT_PRESSURE], c[g + G_LEAKAGE_MULTIPLIER], c, g + G_ACTUATOR
            )
            refill = refill_flow(p_manifold, p_ext, c, g + G_REFILL)
            dy[b + EXT] = -q_ext + refill - c[g + G_ACTUATOR + ACTUATOR_EXTEND_AREA] * stroke_rate - internal - out_ext
            dy[b + RET] = -q_ret + c[g + G_ACTUATOR + ACTUATOR_RETRACT_AREA] * stroke_rate + internal - out_ret
            dy[b + Q_EXT] = line_flow_rate_of_change(q_ext, alpha, p_ext, p_manifold, c, g + G_EXTEND_LINE)
            dy[b + Q_RET] = line_flow_rate_of_change(q_ret, alpha, p_ret, p_manifold, c, g + G_RETRACT_LINE)
            manifold_inflow += q_ext + q_ret - refill
        if moving:
            weight = gear_weight_torque(alpha, c[C_GRAVITY], c[C_LOAD_FACTOR], c[C_ROLL], c[C_PITCH], c, g + G_BODY)
            drag = 0.0
            if c[C_AERO] != 0.0 and c[g + G_HAS_DRAG] != 0.0:
                drag = nose_drag_torque(alpha, c[C_DYNAMIC_PRESSURE], c[C_ANGLE_OF_ATTACK], c, g + G_DRAG)
            hydraulic = actuator_force(p_ext, p_ret, c, g + G_ACTUATOR) * ds_dalpha if hydraulics else 0.0
            spring = gear_lock_spring(alpha, c, g + G_BODY)
            friction = gear_friction(omega, c[g + G_FRICTION_MULTIPLIER], c, g + G_BODY)
            net = weight + drag + hydraulic + spring - friction
            if alpha <= 0.0 and omega <= 0.0 and net < 0.0:
                net = 0.0  # released but pushed up (e.g. near 0 g): it rests on its stowed stop
            dy[b + ANGLE] = omega
            dy[b + OMEGA] = net / c[g + G_BODY + BODY_INERTIA]
            dy[b + W_WEIGHT] = weight * omega
            dy[b + W_DRAG] = drag * omega
            dy[b + W_ACT] = hydraulic * omega
            dy[b + W_SPRING] = spring * omega
            dy[b + W_FRIC] = friction * omega
    if hydraulics:
        q_return = y[Q_RETURN]
        friction, inertance = tube_friction_and_inertance(q_return, c, C_RETURN_TUBE)
        dy[MANIFOLD] = manifold_inflow - q_return
        dy[Q_RETURN] = (p_manifold - c[C_RESERVOIR_PRESSURE] - friction) / inertance
