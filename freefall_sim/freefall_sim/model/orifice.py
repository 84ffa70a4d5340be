"""Restrictors and valve ports: the orifice law, Eq. (11), with the paper's two discharge-coefficient models.

- sharp-edged: Cd = 0.60 (Merritt), with the laminar limit of a sharp orifice, Cd = delta sqrt(Re) with
  delta = 0.2 (Merritt), below Re ~ 9 where the two meet. This removes the infinite slope of sqrt(dp) at zero
  flow (Eq. 11 alone is not Lipschitz there) by physics, not by a tuning constant.
- length-dependent: Cd from the orifice length, diameter and local Reynolds number, Eqs. (12)-(14). The two
  branches differ by ~2% where they meet (D Re / L = 50); 1/Cd^2 is blended across 40..62.5 so the law is
  continuous with a continuous slope. Eq. (13) is linear in Q at low Re (laminar), so it needs no other
  regularization.

Flows are signed; the pressure drop has the sign of the flow.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from freefall_sim.model.fluid import FluidState
from freefall_sim.model.jit import kernel
from freefall_sim.model.smooth import smoothstep

SHARP_EDGED_CD = 0.60  # Merritt (1967), the paper's value for sharp-edged restrictors and valve ports
LAMINAR_DELTA = 0.2  # Cd = delta * sqrt(Re) for a sharp orifice in laminar flow (Merritt 1967)
_BLEND_LOW, _BLEND_HIGH = 40.0, 62.5  # blend window of D Re / L around the boundary
# A bound orifice's constants, in the order orifice_pressure_drop reads them from its block.
ORIFICE_CONSTANTS = ("sharp_edged", "k_turbulent", "q_laminar", "drop_per_inv_cd2", "ratio_per_flow")
ORIFICE_SIZE = len(ORIFICE_CONSTANTS)


@kernel
def inverse_cd_squared(ratio: float) -> float:
    """1/Cd^2 of an orifice with length at D Re / L = ``ratio`` (> 0), Eqs. (12)-(13), blended across 50."""
    if ratio >= _BLEND_HIGH:
        return 1.5 + 13.74 / math.sqrt(ratio)  # Eq. (12)
    if ratio <= _BLEND_LOW:
        return 2.28 + 64.0 / ratio  # Eq. (13)
    w = smoothstep(ratio, _BLEND_LOW, _BLEND_HIGH)
    return (1.0 - w) * (2.28 + 64.0 / ratio) + w * (1.5 + 13.74 / math.sqrt(ratio))


def cd_long_orifice(diameter: float, length: float, reynolds: float) -> float:
    """Discharge coefficient of an orifice with length, Eqs. (12)-(13), blended across D Re / L = 50."""
    ratio = diameter * reynolds / length  # D_o Re_o / L_o
    return 1.0 / math.sqrt(inverse_cd_squared(ratio)) if ratio > 0 else 0.0


@dataclass
class Orifice:
    """A restrictor or valve port of given diameter (m); ``length`` (m) > 0 selects Eqs. (12)-(14)."""

    diameter: float
    length: float = 0.0
    area_fraction: float = 1.0  # remaining flow area (a clog fault lowers it)

    def bind(self, fluid: FluidState) -> None:
        """Precompute the constants for a fluid state (call again when fluid or area change).

        A clogged orifice behaves as one of the same length with the reduced area's diameter.
        """
        self.sharp_edged = self.length <= 0.0  # the sharp-edged Cd = 0.6 applies (no length given)
        self.effective_diameter = self.diameter * math.sqrt(self.area_fraction)
        self.area = math.pi / 4.0 * self.effective_diameter**2
        self.rho = fluid.density
        # Re_o = 4 rho |Q| / (mu pi D_o), Eq. (14), per unit flow
        self.re_per_flow = 4.0 * fluid.density / (fluid.dynamic_viscosity * math.pi * self.effective_diameter)
        self.k_turbulent = self.rho / (2.0 * (SHARP_EDGED_CD * self.area) ** 2)  # dp = k Q^2 at Cd = 0.6
        # Flow below which a sharp orifice is laminar: Re where delta sqrt(Re) reaches Cd = 0.6.
        self.q_laminar = (SHARP_EDGED_CD / LAMINAR_DELTA) ** 2 / self.re_per_flow
        # Eqs. (12)-(14) per unit flow: D Re / L = ratio_per_flow |Q|; dp = drop_per_inv_cd2 Q |Q| / Cd^2
        self.ratio_per_flow = self.effective_diameter * self.re_per_flow / self.length if self.length > 0 else 0.0
        self.drop_per_inv_cd2 = self.rho / (2.0 * self.area**2)
        self.constants = np.array([float(getattr(self, name)) for name in ORIFICE_CONSTANTS])

    def discharge_coefficient(self, flow: float) -> float:
        """Cd at this signed flow (m^3/s)."""
        reynolds = self.re_per_flow * abs(flow)
        if self.sharp_edged:
            return SHARP_EDGED_CD * math.sqrt(abs(flow) / math.hypot(flow, self.q_laminar)) if flow else 0.0
        return cd_long_orifice(self.effective_diameter, self.length, reynolds)

    def pressure_drop(self, flow: float) -> float:
        """Pressure drop (Pa) across the orifice for a signed flow (m^3/s), from Eq. (11)."""
        return orifice_pressure_drop(flow, self.constants, 0)


@kernel
def orifice_pressure_drop(flow: float, c: np.ndarray, o: int) -> float:
    """Pressure drop (Pa) for a signed flow (m^3/s) across the orifice whose ORIFICE_CONSTANTS start at c[o]."""
    if c[o] != 0.0:  # sharp-edged
        # dp = rho/2 Q |Q| / (Cd A)^2 with Cd -> delta sqrt(Re) below Re ~ 9: dp = k Q sqrt(Q^2 + Q_lam^2)
        # (sqrt, not hypot: flows are far from overflow, and libm's hypot costs several times a sqrt)
        return c[o + 1] * flow * math.sqrt(flow * flow + c[o + 2] * c[o + 2])
    magnitude = abs(flow)
    if magnitude == 0.0:
        return 0.0
    return c[o + 3] * flow * magnitude * inverse_cd_squared(c[o + 4] * magnitude)
