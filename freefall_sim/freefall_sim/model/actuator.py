"""Double-acting single-rod actuator: attachment geometry (stroke and torque arm), chambers, force, leakage.

Geometry, in the gear's swing plane with the pivot at the origin, x along the stowed gear and y toward the
side the gear swings away from: the rod end is fixed to the gear at ``gear_attachment_radius`` from the pivot,
``gear_attachment_angle`` ahead of the gear axis, so it sits at rho (cos(beta - alpha), sin(beta - alpha));
the barrel end is fixed to the structure at (structure_x, structure_y). The actuator length l(alpha) is the
distance between the two; the stroke is |l(alpha) - l(0)| and the torque arm r(alpha) = dl/dalpha, exactly
the derivative of the stroke (virtual work), so the hydraulic torque and the chamber volume changes agree.

Chambers. The *extend* chamber is the one that grows as the gear extends: the cap (full bore) side when the
actuator lengthens with the extension (r > 0, the paper's nose gear, Eq. 22), the annulus when it shortens
(r < 0, the paper's main gears, Eq. 23). Its hydraulic force pushes the gear down:
F = P_ext A_ext - P_ret A_ret (Eq. 21) and the torque is H = F |r|.

Leakage (Eqs 15-16): internal C_ip (P_ext - P_ret) from the extend to the retract chamber; external
C_ep (P - p_ambient) from each chamber overboard, zero when the chamber is below ambient (no fluid comes in).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from freefall_common.gears import EXTENDED_ANGLE
from freefall_sim.model.jit import kernel
from freefall_sim.model.params import ParameterError
from freefall_sim.model.smooth import softplus

MIN_TORQUE_ARM = 0.01  # m: below this the actuator is near toggle and the geometry is refused
_EXTERNAL_LEAK_KNEE = 1e3  # Pa, width of the smooth switch-off of external leakage below ambient
# An actuator's constants, in the order the actuator_* kernels read them from its block.
ACTUATOR_CONSTANTS = (
    "gear_attachment_radius",
    "gear_attachment_angle",
    "structure_x",
    "structure_y",
    "length_retracted",
    "full_stroke",
    "extend_area",
    "retract_area",
    "dead_volume",
    "internal_leakage",
    "external_leakage",
)
ACTUATOR_SIZE = len(ACTUATOR_CONSTANTS)
(_RHO, _BETA, _SX, _SY, _L0, _FULL_STROKE, ACTUATOR_EXTEND_AREA, ACTUATOR_RETRACT_AREA, _V_DEAD, _C_IP, _C_EP) = range(
    ACTUATOR_SIZE
)


@kernel
def torque_arm_range(c: np.ndarray, o: int, intervals: int) -> tuple[float, float, float]:
    """Smallest |r|, lowest and highest torque arm r (m/rad) at ``intervals + 1`` angles from stowed to
    extended."""
    smallest, lowest, highest = math.inf, math.inf, -math.inf
    for i in range(intervals + 1):
        arm = actuator_length_and_arm(EXTENDED_ANGLE * i / intervals, c, o)[1]
        smallest, lowest, highest = min(smallest, abs(arm)), min(lowest, arm), max(highest, arm)
    return smallest, lowest, highest


@kernel
def actuator_length_and_arm(alpha: float, c: np.ndarray, o: int) -> tuple[float, float]:
    """Actuator length l (m) and torque arm r = dl/dalpha (m/rad) at gear angle ``alpha``."""
    rho, phase = c[o + _RHO], c[o + _BETA] - alpha
    gx, gy = rho * math.cos(phase), rho * math.sin(phase)
    dx, dy = gx - c[o + _SX], gy - c[o + _SY]
    length = math.sqrt(dx * dx + dy * dy)  # m (not hypot: lengths of metres, and a sqrt is cheaper)
    # d(g)/dalpha = rho (sin(phase), -cos(phase))
    return length, (dx * rho * math.sin(phase) - dy * rho * math.cos(phase)) / length


@kernel
def actuator_stroke_and_rate(alpha: float, c: np.ndarray, o: int) -> tuple[float, float]:
    """Stroke from the gear-up position (m) and its rate per gear angle ds/dalpha = |r| (m/rad)."""
    length, arm = actuator_length_and_arm(alpha, c, o)
    return abs(length - c[o + _L0]), abs(arm)


@kernel
def actuator_chamber_volumes(stroke: float, c: np.ndarray, o: int) -> tuple[float, float]:
    """Extend and retract chamber volumes (m^3) at ``stroke`` (m)."""
    return (
        c[o + _V_DEAD] + c[o + ACTUATOR_EXTEND_AREA] * stroke,
        c[o + _V_DEAD] + c[o + ACTUATOR_RETRACT_AREA] * (c[o + _FULL_STROKE] - stroke),
    )


@kernel
def actuator_force(extend_pressure: float, retract_pressure: float, c: np.ndarray, o: int) -> float:
    """Hydraulic force (N) pushing the gear toward extension, Eq. (21)."""
    return extend_pressure * c[o + ACTUATOR_EXTEND_AREA] - retract_pressure * c[o + ACTUATOR_RETRACT_AREA]


@kernel
def actuator_leakages(
    extend_pressure: float, retract_pressure: float, ambient_pressure: float, multiplier: float, c: np.ndarray, o: int
) -> tuple[float, float, float]:
    """``(internal ext->ret, external from ext, external from ret)`` leakage flows (m^3/s), Eqs. (15)-(16)."""
    internal = multiplier * c[o + _C_IP] * (extend_pressure - retract_pressure)
    c_ep, knee = multiplier * c[o + _C_EP], _EXTERNAL_LEAK_KNEE
    return (
        internal,
        c_ep * knee * softplus((extend_pressure - ambient_pressure) / knee),
        c_ep * knee * softplus((retract_pressure - ambient_pressure) / knee),
    )


@dataclass
class Actuator:
    """One gear actuator; ``prefix`` (the gear id) names parameters in errors."""

    prefix: str
    bore: float  # m
    rod_diameter: float  # m
    dead_volume: float  # m^3, each chamber at its end of stroke (ports, hose to the restrictor)
    barrel_wall_thickness: float  # m
    internal_leakage: float  # m^3/(s Pa), C_ip
    external_leakage: float  # m^3/(s Pa), C_ep
    gear_attachment_radius: float  # m
    gear_attachment_angle: float  # rad
    structure_x: float  # m
    structure_y: float  # m

    def __post_init__(self) -> None:
        if not self.rod_diameter < self.bore:
            raise ParameterError(
                f"{self.prefix}.actuator_rod_diameter ({self.rod_diameter:g} m) must be smaller "
                f"than {self.prefix}.actuator_bore ({self.bore:g} m)"
            )
        self.constants = np.zeros(ACTUATOR_SIZE)
        self.constants[[_RHO, _BETA, _SX, _SY]] = (
            self.gear_attachment_radius,
            self.gear_attachment_angle,
            self.structure_x,
            self.structure_y,
        )
        self.length_retracted = self.length_and_arm(0.0)[0]
        self.length_extended = self.length_and_arm(EXTENDED_ANGLE)[0]
        self.full_stroke = abs(self.length_extended - self.length_retracted)
        self.lengthens = self.length_extended > self.length_retracted
        smallest, lowest, highest = torque_arm_range(self.constants, 0, 180)
        if smallest < MIN_TORQUE_ARM or lowest * highest <= 0:
            raise ParameterError(
                f"{self.prefix}: the actuator attachment (actuator_gear_attachment_radius/_angle, "
                f"actuator_structure_x/_y) gives a torque arm from {lowest:.4f} to {highest:.4f} m over the "
                f"extension; it must keep one sign with |r| >= {MIN_TORQUE_ARM} m (no toggle)"
            )
        cap = math.pi / 4.0 * self.bore**2
        annulus = cap - math.pi / 4.0 * self.rod_diameter**2
        self.extend_area, self.retract_area = (cap, annulus) if self.lengthens else (annulus, cap)
        self.constants[:] = [getattr(self, name) for name in ACTUATOR_CONSTANTS]

    def length_and_arm(self, alpha: float) -> tuple[float, float]:
        """Actuator length l (m) and torque arm r = dl/dalpha (m/rad) at gear angle ``alpha``."""
        return actuator_length_and_arm(alpha, self.constants, 0)

    def stroke_and_rate(self, alpha: float) -> tuple[float, float]:
        """Stroke from the gear-up position (m) and its rate per gear angle ds/dalpha = |r| (m/rad)."""
        return actuator_stroke_and_rate(alpha, self.constants, 0)

    def chamber_volumes(self, stroke: float) -> tuple[float, float]:
        """Extend and retract chamber volumes (m^3) at ``stroke`` (m)."""
        return actuator_chamber_volumes(stroke, self.constants, 0)

    def force(self, extend_pressure: float, retract_pressure: float) -> float:
        """Hydraulic force (N) pushing the gear toward extension, Eq. (21)."""
        return actuator_force(extend_pressure, retract_pressure, self.constants, 0)
