"""Landing-gear rigid-body dynamics: weight torque (Eqs 17-18), friction (Eqs 19-20, plus Coulomb), Newton (29-30).

Angle convention (contract): alpha = 0 retracted (up-locked), pi/2 extended; the down-lock engages at 89 deg
and then holds the gear at pi/2 with zero velocity (paper, Section 3).

Swing geometry (each gear's :class:`~freefall_common.gears.Swing` and side). The nose gear swings in the
aircraft's plane of symmetry (longitudinal), stowed pointing forward and extending down and aft; the main gears
swing in lateral planes, stowed pointing inboard and extending down and outboard. The weight torque is the
apparent weight n m g times the horizontal lever arm of the CG, so it falls as the gear nears vertical (Eq. 17,
nose; Eq. 18, mains). Right wing down (roll > 0) tilts the left gear's stowed arm down, giving
cos(alpha + roll) for the left gear and cos(alpha - roll) for the right: the +/- of Eq. (18). The normal load
factor n scales the apparent gravity; roll and pitch tilt it (the paper's
quasi-static treatment, Eqs 17-18 times n).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from freefall_common.gears import Swing
from freefall_sim.model.jit import kernel
from freefall_sim.model.smooth import smoothstep

LOCK_SPRING_BLEND = math.radians(1.0)  # rad, half-width of the lock spring's engagement
# rad/s: Coulomb friction is T_c tanh(omega / COULOMB_SMOOTHING), a smooth sign (full within ~0.6 deg/s); a
# sharper one only stiffens the ODE at the release, where the weight torque is far above T_c anyway.
COULOMB_SMOOTHING = 0.01
# A gear body's constants, in the order the gear_* kernels read them from its block.
BODY_CONSTANTS = (
    "lateral",
    "side",
    "mass",
    "cg_distance",
    "moment_of_inertia",
    "viscous_friction",
    "coulomb_friction",
    "lock_spring_torque",
    "lock_spring_engage_angle",
)
BODY_SIZE = len(BODY_CONSTANTS)
(_LATERAL, _SIDE, _MASS, _CG, BODY_INERTIA, _VISCOUS, _COULOMB, _SPRING_TORQUE, _SPRING_ANGLE) = range(BODY_SIZE)


@kernel
def gear_weight_torque(
    alpha: float, gravity: float, load_factor: float, roll: float, pitch: float, c: np.ndarray, o: int
) -> float:
    """Extending torque of the apparent weight (N m), Eq. (17) nose / Eq. (18) mains, times n."""
    weight_moment = load_factor * c[o + _MASS] * gravity * c[o + _CG]
    if c[o + _LATERAL] == 0.0:
        return weight_moment * math.cos(roll) * math.cos(alpha - pitch)
    return weight_moment * math.cos(pitch) * math.cos(alpha + c[o + _SIDE] * roll)


@kernel
def gear_friction(omega: float, multiplier: float, c: np.ndarray, o: int) -> float:
    """Friction torque (N m) opposing ``omega`` (rad/s): viscous B omega (Eqs 19-20) plus Coulomb T_c (bearings,
    door linkage), both times ``multiplier`` (a friction fault)."""
    return multiplier * (c[o + _VISCOUS] * omega + c[o + _COULOMB] * math.tanh(omega / COULOMB_SMOOTHING))


@kernel
def gear_lock_spring(alpha: float, c: np.ndarray, o: int) -> float:
    """Extending torque (N m) of the down-lock springs, engaging over +/-LOCK_SPRING_BLEND about their angle."""
    engage = c[o + _SPRING_ANGLE]
    return c[o + _SPRING_TORQUE] * smoothstep(alpha, engage - LOCK_SPRING_BLEND, engage + LOCK_SPRING_BLEND)


@dataclass(frozen=True)
class GearBody:
    """Mass properties of one gear (swinging parts) about its pivot."""

    gear_id: str
    swing: Swing  # longitudinal (Eq. 17) or lateral (Eq. 18)
    side: int  # +1 left, -1 right: the sign of roll in Eq. 18 (lateral swings)
    mass: float  # kg
    cg_distance: float  # m, pivot to CG ("a")
    moment_of_inertia: float  # kg m^2 about the pivot
    length: float  # m, pivot to wheel axle ("l")
    viscous_friction: float  # N m s/rad ("B"), bearings and mechanism
    coulomb_friction: float  # N m, dry friction of bearings, seals and the door linkage
    lock_spring_torque: float  # N m, down-lock spring's pull on the gear once engaged
    lock_spring_engage_angle: float  # rad, where the lock links start to pull (engagement spread over +/-1 deg)

    @property
    def lateral(self) -> bool:
        """Whether the gear swings in a transverse plane (a wing-mounted main gear)."""
        return self.swing is Swing.LATERAL

    @cached_property
    def constants(self) -> np.ndarray:
        """BODY_CONSTANTS as the kernels read them."""
        return np.array([float(getattr(self, name)) for name in BODY_CONSTANTS])

    def weight_torque(
        self,
        alpha: float,
        gravity: float,
        load_factor: float,
        roll: float,
        pitch: float,
    ) -> float:
        """Extending torque of the apparent weight (N m), Eq. (17) nose / Eq. (18) mains, times n."""
        return gear_weight_torque(alpha, gravity, load_factor, roll, pitch, self.constants, 0)

    def potential_drop(
        self,
        alpha: float,
        gravity: float,
        load_factor: float,
        roll: float,
        pitch: float,
    ) -> float:
        """Work (J) the apparent weight does from alpha = 0 to ``alpha``: the integral of weight_torque."""
        weight_moment = load_factor * self.mass * gravity * self.cg_distance
        if not self.lateral:
            return weight_moment * math.cos(roll) * (math.sin(alpha - pitch) + math.sin(pitch))
        phase = self.side * roll
        return weight_moment * math.cos(pitch) * (math.sin(alpha + phase) - math.sin(phase))

    def friction(self, omega: float, multiplier: float = 1.0) -> float:
        """Friction torque (N m) opposing ``omega`` (rad/s), viscous plus Coulomb."""
        return gear_friction(omega, multiplier, self.constants, 0)

    def lock_spring(self, alpha: float) -> float:
        """Extending torque (N m) of the down-lock springs: they pull the lock links over centre in the last
        degrees of travel (not in the paper's model; it makes the lock robust to an uphill last few degrees
        when the aircraft is rolled)."""
        return gear_lock_spring(alpha, self.constants, 0)
