"""Actuator sizing from the model's own loads (no ROS): the bore that retracts a gear with a stated margin.

A retraction actuator must lift the gear against its weight and, for a gear that extends backwards into the
airflow (the nose gear), against the drag that would blow it down. At each angle the torque it needs is the
weight torque at 1 g plus the drag torque at the gear's limiting speed; the torque it makes is the system
pressure on its retracting area times its arm. The bore is the smallest that makes ``margin`` times the need
at every angle from stowed to the lock. The free-fall extension then lives with that actuator: its
displacement is what the damping of the circuit has to brake.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from freefall_common.gears import DOWNLOCK_ANGLE
from freefall_sim.model import ParameterSet
from freefall_sim.model.atmosphere import isa
from freefall_sim.model.system import build_gear

SYSTEM_PRESSURE = 207e5  # Pa: a transport jet's 3,000 psi hydraulic system
RETRACTION_MARGIN = 2.0  # torque the actuator makes over the torque the gear needs, at the worst angle
RETRACTION_AIRSPEED = 128.6  # m/s: 250 kt, the landing-gear operating speed V_LO of the class, at sea level
SIZING_ANGLES = 400  # angles from stowed to the down-lock where the torques are compared


@dataclass(frozen=True)
class Sizing:
    """One gear's retraction sizing."""

    gear_id: str
    bore: float  # m, the smallest bore that meets the margin
    worst_angle: float  # rad, where the margin binds
    largest_need: float  # N m, the largest torque the gear needs (weight plus drag)
    largest_weight_torque: float  # N m
    largest_drag_torque: float  # N m


def retraction_torques(params: ParameterSet, gear_id: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(angles rad, weight torque N m, drag torque N m)`` the retraction works against, stowed to the lock."""
    gear = build_gear(params, gear_id)
    angles = np.linspace(0.0, DOWNLOCK_ANGLE, SIZING_ANGLES)
    dynamic_pressure = 0.5 * isa(0.0)[2] * RETRACTION_AIRSPEED**2
    weight = np.array([gear.body.weight_torque(a, 9.80665, 1.0, 0.0, 0.0) for a in angles])
    drag = np.array([gear.drag.torque(a, dynamic_pressure, 0.0) if gear.drag else 0.0 for a in angles])
    return angles, weight, np.maximum(drag, 0.0)


def size_actuator(params: ParameterSet, gear_id: str, margin: float = RETRACTION_MARGIN) -> Sizing:
    """The bore (m) whose retracting area at SYSTEM_PRESSURE makes ``margin`` times the torque the gear needs
    at every angle (the rod, geometry and everything else as in ``params``)."""
    angles, weight, drag = retraction_torques(params, gear_id)
    need = weight + drag

    def worst(bore: float) -> tuple[float, int]:
        actuator = build_gear(params.with_values({f"{gear_id}.actuator_bore": bore}, "sizing"), gear_id).actuator
        arms = np.array([abs(actuator.stroke_and_rate(a)[1]) for a in angles])
        ratios = SYSTEM_PRESSURE * actuator.retract_area * arms / need
        index = int(np.argmin(ratios))
        return float(ratios[index]), index

    rod = params.number(f"{gear_id}.actuator_rod_diameter")
    bore = brentq(lambda b: worst(b)[0] - margin, rod * 1.05, 0.3, xtol=1e-6)
    return Sizing(
        gear_id, bore, float(angles[worst(bore)[1]]), float(need.max()), float(weight.max()), float(drag.max())
    )


def rounded_up(bore: float) -> float:
    """A bore (m) rounded up to the next whole millimetre."""
    return math.ceil(bore * 1e3 - 1e-9) / 1e3
