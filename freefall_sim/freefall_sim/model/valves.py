"""Valves of a gear's lines: the restriction at the actuator port, and the free-fall valve's refill check valve.

**Restriction.** Each line leaves its actuator chamber through a restrictor (Eqs 11-14) and, depending on the
circuit, a parallel path that is open always or only at times (``TOPOLOGIES``):

- ``series``: the restrictor alone carries the line's flow (the paper's Section 2 circuit).
- ``bypass``: a fixed sharp-edged orifice in parallel, always open (a path around the restrictor, so that a
  clogged restrictor cannot stop the extension).
- ``one_way``: a check valve in parallel, open for flow in its free direction once the pressure across it passes
  its cracking pressure (a "restrictor check valve": damped one way, free the other).
- ``snubber``: the chamber's main port in parallel, covered by a spear over the last part of the extension
  (from ``snubber_angle`` over ``SNUBBER_CLOSING``), after which only the restrictor remains (end-of-stroke
  cushioning).

The two paths see the same pressure drop and share the flow; the split is solved in the kernel (Newton on the
restrictor's flow, bracketed), so the pair's drop is a smooth function of the line's flow, the gear angle and
the drop itself (a check valve opens with the drop across it). The parallel path is sharp-edged (Cd 0.6 with the
laminar limit, as the valve ports); its open fraction scales its area.

**Refill valve.** A check valve from the return manifold straight into the chamber that grows as the gear
extends, opening from its cracking pressure: when that chamber's own line cannot feed it, the refill valve
does, and the chamber does not cavitate. Diameter 0 = none.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from freefall_sim.model.fluid import FluidState
from freefall_sim.model.jit import kernel
from freefall_sim.model.orifice import ORIFICE_SIZE, Orifice, orifice_pressure_drop
from freefall_sim.model.smooth import smoothstep

TOPOLOGIES = ("series", "bypass", "one_way", "snubber")
SERIES, BYPASS, ONE_WAY, SNUBBER = range(len(TOPOLOGIES))
CHECK_DIRECTIONS = ("into_actuator", "out_of_actuator")  # the free direction of a one-way restrictor
SNUBBER_CLOSING = math.radians(3.0)  # rad of gear travel over which the spear covers the main port
_SPLIT_ITERATIONS = 60  # bound on the split's Illinois iterations (it converges in ~10)
_SPLIT_TOLERANCE = 1e-13  # relative flow tolerance of the split
# A bound restriction's constants: its restrictor's, its parallel path's, then these.
RESTRICTION_RESTRICTOR, RESTRICTION_PARALLEL = 0, ORIFICE_SIZE
(_TOPOLOGY, _FREE_SIGN, _SNUBBER_ANGLE, _CRACKING, _FULL_OPEN) = range(2 * ORIFICE_SIZE, 2 * ORIFICE_SIZE + 5)
RESTRICTION_SIZE = 2 * ORIFICE_SIZE + 5
# A bound refill valve's constants: its orifice's, then cracking and full-open pressure.
REFILL_CRACKING, REFILL_FULL_OPEN = ORIFICE_SIZE, ORIFICE_SIZE + 1
REFILL_SIZE = ORIFICE_SIZE + 2


@kernel
def sharp_flow(drop: float, k: float, q_laminar: float) -> float:
    """Flow (m^3/s) of a sharp-edged orifice at a signed pressure drop (Pa): the inverse of
    ``drop = k Q sqrt(Q^2 + q_laminar^2)`` (orifice.py), in closed form."""
    if drop == 0.0:
        return 0.0
    ratio = drop / k
    ql2 = q_laminar * q_laminar
    magnitude = math.sqrt(2.0 * ratio * ratio / (ql2 + math.sqrt(ql2 * ql2 + 4.0 * ratio * ratio)))
    return magnitude if drop > 0.0 else -magnitude


@kernel
def _parallel_flow(drop: float, alpha: float, c: np.ndarray, o: int) -> float:
    """Flow (m^3/s) of the parallel path at the pair's pressure drop (Pa) and gear angle (rad)."""
    topology = c[o + _TOPOLOGY]
    if topology == BYPASS:
        opening = 1.0
    elif topology == ONE_WAY:
        opening = smoothstep(c[o + _FREE_SIGN] * drop, c[o + _CRACKING], c[o + _FULL_OPEN])
    elif topology == SNUBBER:
        opening = 1.0 - smoothstep(alpha, c[o + _SNUBBER_ANGLE], c[o + _SNUBBER_ANGLE] + SNUBBER_CLOSING)
    else:
        return 0.0
    if opening <= 0.0:
        return 0.0
    p = o + RESTRICTION_PARALLEL
    # The open fraction scales the area: k ~ 1/A^2, and the laminar flow ~ the diameter ~ sqrt(A).
    return sharp_flow(drop, c[p + 1] / (opening * opening), c[p + 2] * math.sqrt(opening))


@kernel
def restriction_pressure_drop(flow: float, alpha: float, c: np.ndarray, o: int) -> float:
    """Pressure drop (Pa) across the restriction whose constants start at ``c[o]`` for the line's signed flow
    (m^3/s, positive out of the actuator) at gear angle ``alpha`` (rad): the restrictor and its parallel path
    share the flow at one common drop."""
    restrictor = o + RESTRICTION_RESTRICTOR
    if c[o + _TOPOLOGY] == SERIES or flow == 0.0:
        return orifice_pressure_drop(flow, c, restrictor)
    # The restrictor's share q_r lies in [0, flow]; the mismatch q_r + q_parallel(drop(q_r)) - flow rises with
    # q_r, from -flow at q_r = 0 (no drop, no parallel flow) to q_parallel(drop(flow)) at q_r = flow. Illinois
    # regula falsi keeps the bracket.
    drop = orifice_pressure_drop(flow, c, restrictor)  # the restrictor takes it all
    mismatch = _parallel_flow(drop, alpha, c, o) + flow - flow  # as the loop's, at share = flow: same rounding
    if (mismatch <= 0.0) if flow > 0.0 else (mismatch >= 0.0):  # the parallel path is shut
        return drop
    a, fa, b, fb = (0.0, -flow, flow, mismatch) if flow > 0.0 else (flow, mismatch, 0.0, -flow)
    tolerance = _SPLIT_TOLERANCE * abs(flow)
    side = 0
    for _ in range(_SPLIT_ITERATIONS):
        share = (a * fb - b * fa) / (fb - fa)
        drop = orifice_pressure_drop(share, c, restrictor)
        mismatch = _parallel_flow(drop, alpha, c, o) + share - flow
        if abs(mismatch) <= tolerance or b - a <= tolerance:
            break
        if mismatch > 0.0:
            b, fb = share, mismatch
            if side == -1:
                fa *= 0.5
            side = -1
        else:
            a, fa = share, mismatch
            if side == 1:
                fb *= 0.5
            side = 1
    return drop


@kernel
def refill_flow(manifold_pressure: float, chamber_pressure: float, c: np.ndarray, o: int) -> float:
    """Flow (m^3/s) of a refill check valve from the manifold into its chamber (never the other way)."""
    drop = manifold_pressure - chamber_pressure
    opening = smoothstep(drop, c[o + REFILL_CRACKING], c[o + REFILL_FULL_OPEN])
    if opening <= 0.0 or c[o + 1] == 0.0:
        return 0.0
    return sharp_flow(drop, c[o + 1] / (opening * opening), c[o + 2] * math.sqrt(opening))


@dataclass
class Restriction:
    """The restrictor at an actuator port and its parallel path (``topology``, one of TOPOLOGIES)."""

    restrictor: Orifice
    topology: str = "series"
    parallel: Orifice | None = None  # sharp-edged: bypass orifice, check valve seat or snubber main port
    free_direction: str = "into_actuator"  # one_way: the direction the check valve lets flow freely
    snubber_angle: float = math.pi / 2  # rad, snubber: gear angle where the spear starts covering the port
    cracking_pressure: float = 0.0  # Pa, one_way: drop at which the check valve starts to open
    full_open_pressure: float = 1.0  # Pa, one_way: drop at which it is fully open

    def set_area_fraction(self, fraction: float) -> None:
        """Keep ``fraction`` of every path's area (a clog: contamination narrows the whole block); bind after."""
        self.restrictor.area_fraction = fraction
        if self.parallel is not None:
            self.parallel.area_fraction = fraction

    def bind(self, fluid: FluidState) -> None:
        """Precompute the constants for a fluid state."""
        self.restrictor.bind(fluid)
        parallel = self.parallel if self.parallel is not None else Orifice(self.restrictor.diameter)
        parallel.bind(fluid)
        # The line's flow is positive out of the actuator: a check valve free into the actuator opens on a
        # negative drop.
        free_sign = 1.0 if self.free_direction == "out_of_actuator" else -1.0
        self.constants = np.concatenate(
            [
                self.restrictor.constants,
                parallel.constants,
                [
                    TOPOLOGIES.index(self.topology),
                    free_sign,
                    self.snubber_angle,
                    self.cracking_pressure,
                    self.full_open_pressure,
                ],
            ]
        )

    def pressure_drop(self, flow: float, alpha: float = 0.0) -> float:
        """Pressure drop (Pa) for the line's signed flow (m^3/s, + out of the actuator) at gear angle ``alpha``."""
        return restriction_pressure_drop(flow, alpha, self.constants, 0)

    def parallel_flow(self, drop: float, alpha: float = 0.0) -> float:
        """Flow (m^3/s) of the parallel path alone at the pair's pressure drop (Pa)."""
        return _parallel_flow(drop, alpha, self.constants, 0)


@dataclass
class RefillValve:
    """Check valve from the return manifold into the chamber that grows as the gear extends."""

    diameter: float  # m; 0 = no refill valve
    cracking_pressure: float  # Pa, manifold over chamber at which it starts to open
    full_open_pressure: float  # Pa, at which it is fully open

    def bind(self, fluid: FluidState) -> None:
        """Precompute the constants for a fluid state."""
        orifice = Orifice(max(self.diameter, 1e-6))
        orifice.bind(fluid)
        constants = orifice.constants.copy()
        if self.diameter <= 0.0:
            constants[1] = 0.0  # no valve: refill_flow reads k = 0 as absent
        self.constants = np.concatenate([constants, [self.cracking_pressure, self.full_open_pressure]])

    def flow(self, manifold_pressure: float, chamber_pressure: float) -> float:
        """Flow (m^3/s) from the manifold into the chamber."""
        return refill_flow(manifold_pressure, chamber_pressure, self.constants, 0)
