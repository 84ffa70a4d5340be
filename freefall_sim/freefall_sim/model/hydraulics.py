"""Hydraulic discrete elements composed into the gravity-extension circuit.

Compliant volumes (actuator chambers, line ends, the return manifold) carry as state the liquid volume they
hold beyond what fills them at the cavitation pressure, ``stored`` (m^3). Continuity is then exact
(d stored/dt = net inflow - dV/dt) and the pressure is algebraic:

    P = P_cav + P_knee * softplus(beta * stored / (V * P_knee))

which is P_cav + beta stored / V (the linear compressibility of Eqs 15-16) whenever the liquid is compressed,
and falls smoothly onto the floor P_cav when it is not: a negative ``stored`` is the volume of the vapour/air
cavity (the chamber is *cavitating*); it collapses again as liquid comes back. No pressure ever goes below
the floor, and no state is clipped. With a knee of 0 (``fluid.pressure_floor: none``, the paper's Eqs
15-16 taken literally) the law is linear throughout and a pressure may fall below zero.

A line (extend or retract, one per actuator port) runs: actuator chamber -> restriction (the restrictor and
its parallel path, valves.py) -> tube (inertance and friction, Eqs 4-10) -> free-fall valve port -> return
manifold; one flow state carries the whole branch. The
tube's compliance (Eq. 1) is lumped at its valve end, where every line meets the others in the manifold
through a port of ~1/100 of the restrictors' resistance: a separate line-end volume would only add a mode
thousands of times faster than the gear (it stalled the solver for no change in the result).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from freefall_sim.model.fluid import FluidState
from freefall_sim.model.jit import kernel
from freefall_sim.model.orifice import ORIFICE_SIZE, Orifice, orifice_pressure_drop
from freefall_sim.model.smooth import softplus
from freefall_sim.model.tube import TUBE_SIZE, Tube, tube_friction_and_inertance
from freefall_sim.model.valves import RESTRICTION_SIZE, Restriction, restriction_pressure_drop

CAVITATION_KNEE = 5e3  # Pa: width of the smooth onset of the pressure floor (sharper only stiffens the ODE)
PRESSURE_FLOORS = ("cavitation", "none")  # hydraulics.pressure_floor: the floor above, or none (paper-literal)
# A bound line's constants: its restriction's, its tube's, then its valve port's.
LINE_RESTRICTION, LINE_TUBE, LINE_PORT = 0, RESTRICTION_SIZE, RESTRICTION_SIZE + TUBE_SIZE
LINE_SIZE = LINE_PORT + ORIFICE_SIZE


@kernel
def storage_pressure(stored: float, volume: float, bulk_modulus: float, floor: float, knee: float) -> float:
    """Pressure (Pa abs) of ``volume`` (m^3) holding ``stored`` (m^3) beyond the fill at ``floor`` (Pa abs),
    with effective ``bulk_modulus`` (Pa); ``knee`` (Pa) is the floor's onset width, 0 for no floor."""
    if knee <= 0.0:
        return floor + bulk_modulus * stored / volume
    return floor + knee * softplus(bulk_modulus * stored / (volume * knee))


@kernel
def line_drops(flow: float, alpha: float, c: np.ndarray, o: int) -> tuple[float, float, float, float]:
    """``(restriction, tube friction, valve port, tube inertance)`` of a line at its signed flow (m^3/s, + out of
    the actuator) and gear angle (rad): the three pressure drops (Pa) and the inertance (Pa s^2/m^3)."""
    friction, inertance = tube_friction_and_inertance(flow, c, o + LINE_TUBE)
    return (
        restriction_pressure_drop(flow, alpha, c, o + LINE_RESTRICTION),
        friction,
        orifice_pressure_drop(flow, c, o + LINE_PORT),
        inertance,
    )


@kernel
def line_flow_rate_of_change(
    flow: float, alpha: float, chamber_pressure: float, manifold_pressure: float, c: np.ndarray, o: int
) -> float:
    """dQ/dt (m^3/s^2) of a line's flow (positive out of the actuator), Eq. (4) with the drops, for the line
    whose constants start at ``c[o]``, at gear angle ``alpha`` (rad)."""
    restriction, friction, port, inertance = line_drops(flow, alpha, c, o)
    return (chamber_pressure - manifold_pressure - restriction - friction - port) / inertance


@dataclass
class Storage:
    """Pressure law of a compliant liquid volume with a cavitation floor (``knee`` 0: no floor)."""

    bulk_modulus: float  # Pa, effective (liquid and wall, Eq. 2)
    floor: float  # Pa abs
    knee: float = CAVITATION_KNEE  # Pa

    def pressure(self, stored: float, volume: float) -> float:
        """Pressure (Pa abs) of ``volume`` (m^3) holding ``stored`` (m^3) beyond the floor's fill."""
        return storage_pressure(stored, volume, self.bulk_modulus, self.floor, self.knee)

    def stored_at(self, pressure: float, volume: float) -> float:
        """Inverse of :meth:`pressure` for a pressure above the floor (initial conditions)."""
        if self.knee <= 0.0:
            return (pressure - self.floor) * volume / self.bulk_modulus
        x = (pressure - self.floor) / self.knee
        return (x if x > 30.0 else math.log(math.expm1(x))) * self.knee * volume / self.bulk_modulus


@dataclass
class Line:
    """Restriction, tube and free-fall valve port between an actuator chamber and the return manifold."""

    restriction: Restriction
    tube: Tube
    valve_port: Orifice

    def bind(self, fluid: FluidState) -> None:
        """Precompute the constants of every element for a fluid state."""
        self.restriction.bind(fluid)
        self.tube.bind(fluid)
        self.valve_port.bind(fluid)
        self.constants = np.concatenate([self.restriction.constants, self.tube.constants, self.valve_port.constants])
