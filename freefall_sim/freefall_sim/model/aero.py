"""Nose-gear aerodynamic drag by component build-up (ESDU 79015 method, Eq. 24) and its torque (Eqs 25-28).

Drag of each component = dynamic pressure x reference area x drag coefficient; the inclined structural
components (cylinder, rectangular element) are multiplied by the cross-flow inclination factor
cos^3(angle between the flow and the normal to the strut axis) = sin^3(alpha - aoa). ESDU's coefficient charts
are not available: the coefficients are constants from the parameter file (documented there).

Torque, by extension angle (paper, Section 2.2):
  alpha < alpha1            0: the gear is inside the bay
  alpha1 <= alpha < alpha2  Eq. (25): wheels emerging, wheel drag only, rectangular drag profile
  alpha >= alpha2           Eq. (26): whole gear, triangular profile of length d (Eq. 27), resultant at
                            y = 2d/3 from its top (Eq. 28)
The paper's torque steps at alpha1 (0 -> Eq. 25) and at alpha2 (Eq. 25 -> Eq. 26). A step stalls a
variable-step solver, so each step is spread over +/-1 deg with a smoothstep; outside those windows the
torque is exactly the paper's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from freefall_sim.model.smooth import smoothstep

PHASE_BLEND_HALF_WIDTH = math.radians(1.0)  # rad


@dataclass(frozen=True)
class NoseGearDrag:
    """Drag build-up and torque-arm geometry of the nose gear."""

    length: float  # m, pivot to wheel axle (l_NLG)
    wheel_count: int
    wheel_diameter: float  # m
    wheel_width: float  # m
    wheel_drag_coefficient: float  # on diameter x width, per wheel
    cylinder_length: float  # m
    cylinder_diameter: float  # m
    cylinder_drag_coefficient: float  # on length x diameter
    rectangle_length: float  # m
    rectangle_width: float  # m
    rectangle_drag_coefficient: float  # on length x width
    exposure_start_angle: float  # rad, alpha1: wheels reach the aircraft boundary
    wheels_out_angle: float  # rad, alpha2: wheels completely outside the bay

    def drag_areas(self) -> tuple[float, float, float]:
        """Drag areas C_D S (m^2) of wheels, cylinder and rectangular element (before inclination)."""
        return (self.wheel_count * self.wheel_drag_coefficient * self.wheel_diameter * self.wheel_width,
                self.cylinder_drag_coefficient * self.cylinder_length * self.cylinder_diameter,
                self.rectangle_drag_coefficient * self.rectangle_length * self.rectangle_width)

    def profile_length(self, alpha: float) -> float:
        """d_NLG (m), the drag profile length along the gear, Eq. (27)."""
        a2 = self.wheels_out_angle
        c2 = math.cos(math.pi / 2 - a2)
        return (self.wheel_diameter + self.cylinder_length
                + self.rectangle_length / (1.0 - c2) * (1.0 - c2 / math.cos(math.pi / 2 - alpha)))

    def torque(self, alpha: float, dynamic_pressure: float, angle_of_attack: float) -> float:
        """Extending drag torque G_NLG (N m) at gear angle ``alpha`` (rad)."""
        a1, a2, h = self.exposure_start_angle, self.wheels_out_angle, PHASE_BLEND_HALF_WIDTH
        if alpha <= a1 - h or dynamic_pressure <= 0.0:
            return 0.0
        wheels, cylinder, rectangle = self.drag_areas()
        d_wheels = dynamic_pressure * wheels
        emerging = 0.0
        if alpha < a2 + h:  # Eq. (25)
            emerging = d_wheels * (self.length * a1
                                   + self.wheel_diameter / 2.0 * (1.0 + (alpha - a1) / (a2 - a1)))
        exposed = 0.0
        if alpha > a2 - h:  # Eqs. (24), (26)-(28)
            inclination = max(math.sin(alpha - angle_of_attack), 0.0) ** 3
            drag = d_wheels + dynamic_pressure * (cylinder + rectangle) * inclination
            d = self.profile_length(alpha)
            arm = self.length + self.wheel_diameter / 2.0 - d + 2.0 / 3.0 * d
            exposed = drag * arm * math.sin(alpha - angle_of_attack)
        w = smoothstep(alpha, a2 - h, a2 + h)
        return smoothstep(alpha, a1 - h, a1 + h) * ((1.0 - w) * emerging + w * exposed)
