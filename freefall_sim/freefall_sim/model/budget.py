"""Energy budget of an extension: where each gear's fall energy goes, element by element.

The ODE integrates the mechanical terms with the state (weight, drag, actuator, lock-spring work, friction,
``Simulation``'s audit). This module splits the actuator's braking work, the mechanical power the piston puts
into the fluid, -(P_E A_E - P_R A_R) ds/dt, into the elements that take it. Per chamber, continuity gives the
identity (exact at every instant)

    -P dV/dt = P dS/dt + P Q - P Q_refill + P Q_leak

with S the chamber's stored volume, and along each line P_chamber Q = Q (P_manifold + drops) + I Q dQ/dt.
So the braking work is the sum of

- ``restrictions``: Q x drop of each line's restriction (restrictor and its parallel path, valves.py),
- ``lines``: Q x tube friction drop (Eqs 4-10),
- ``valve_ports``: Q x free-fall valve port drop,
- ``refill_valve``: Q_refill x (P_manifold - P_extend),
- ``leakage``: internal Q_i (P_E - P_R) plus external Q_e P (against ambient, and dissipated),
- ``manifold``: P_manifold x the net volume the gear sends into the manifold, the work done against the
  reservoir's pressurisation and the return line (a gear that draws more than it sends gets it back),
- ``compressibility``: P dS/dt, energy stored in the chambers' liquid and walls (at the floor pressure: the
  work of opening a cavity, nearly nothing),
- ``fluid_inertia``: I Q dQ/dt, the kinetic energy of the lines' fluid.

The powers are sampled on the solver's dense output and integrated by the trapezoid rule up to each gear's
lock; ``residual`` is the actuator work (integrated with the state) minus their sum: the solver's and the
quadrature's error, since the identity itself is exact.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from freefall_common.flight import FlightCondition
from freefall_common.gears import GEAR_IDS
from freefall_sim.model.actuator import actuator_leakages
from freefall_sim.model.extension import DEFAULT_MAX_TIME, run_extension
from freefall_sim.model.hydraulics import line_drops, storage_pressure
from freefall_sim.model.jit import kernel
from freefall_sim.model.params import ParameterSet
from freefall_sim.model.simulation import DEFAULT_RTOL, Simulation
from freefall_sim.model.system import (
    C_AMBIENT_PRESSURE,
    C_CAVITATION_PRESSURE,
    C_GEARS,
    C_MANIFOLD_BULK_MODULUS,
    C_MANIFOLD_VOLUME,
    C_PRESSURE_KNEE,
    EXT,
    G_ACTUATOR,
    G_EXTEND_LINE,
    G_LEAKAGE_MULTIPLIER,
    G_REFILL,
    G_RETRACT_LINE,
    GEAR_BLOCK,
    GEAR_SIZE,
    MANIFOLD,
    Q_EXT,
    Q_RET,
    RET,
    FreefallSystem,
    gear_hydraulic_state,
    rig_rhs,
)
from freefall_sim.model.valves import refill_flow

HYDRAULIC_TERMS = (
    "restrictions",
    "lines",
    "valve_ports",
    "refill_valve",
    "leakage",
    "manifold",
    "compressibility",
    "fluid_inertia",
)
MECHANICAL_TERMS = ("weight_work", "drag_work", "lock_spring_work", "friction_loss", "actuator_work")
DEFAULT_SAMPLE_INTERVAL = 1e-3  # s: the budget's terms move < 1e-6 of the braking work at 4x finer


@kernel
def hydraulic_powers(y: np.ndarray, dy: np.ndarray, c: np.ndarray, index: int, out: np.ndarray) -> None:
    """Fill ``out`` with gear ``index``'s powers (W) in HYDRAULIC_TERMS order at state ``y`` (dy = its rates)."""
    b = index * GEAR_SIZE
    g = C_GEARS + index * GEAR_BLOCK
    alpha = y[b]
    _, _, p_ext, p_ret = gear_hydraulic_state(y, c, index)
    p_manifold = storage_pressure(
        y[MANIFOLD], c[C_MANIFOLD_VOLUME], c[C_MANIFOLD_BULK_MODULUS], c[C_CAVITATION_PRESSURE], c[C_PRESSURE_KNEE]
    )
    q_ext, q_ret = y[b + Q_EXT], y[b + Q_RET]
    r_ext, t_ext, v_ext, i_ext = line_drops(q_ext, alpha, c, g + G_EXTEND_LINE)
    r_ret, t_ret, v_ret, i_ret = line_drops(q_ret, alpha, c, g + G_RETRACT_LINE)
    internal, out_ext, out_ret = actuator_leakages(
        p_ext, p_ret, c[C_AMBIENT_PRESSURE], c[g + G_LEAKAGE_MULTIPLIER], c, g + G_ACTUATOR
    )
    refill = refill_flow(p_manifold, p_ext, c, g + G_REFILL)
    out[0] = q_ext * r_ext + q_ret * r_ret
    out[1] = q_ext * t_ext + q_ret * t_ret
    out[2] = q_ext * v_ext + q_ret * v_ret
    out[3] = refill * (p_manifold - p_ext)
    out[4] = internal * (p_ext - p_ret) + out_ext * p_ext + out_ret * p_ret
    out[5] = p_manifold * (q_ext + q_ret - refill)
    out[6] = p_ext * dy[b + EXT] + p_ret * dy[b + RET]
    out[7] = q_ext * i_ext * dy[b + Q_EXT] + q_ret * i_ret * dy[b + Q_RET]


def energy_budget(
    params: ParameterSet,
    flight: FlightCondition,
    *,
    gear_ids: Sequence[str] = GEAR_IDS,
    sample_interval: float = DEFAULT_SAMPLE_INTERVAL,
    max_time: float = DEFAULT_MAX_TIME,
    rtol: float = DEFAULT_RTOL,
) -> dict[str, dict[str, float]]:
    """Each released gear's energy budget (J) from its release to its lock (or ``max_time``, s): the
    MECHANICAL_TERMS of the ODE's audit, ``kinetic_energy`` at the lock, the HYDRAULIC_TERMS the braking work
    went to (they add up to -actuator_work) and ``residual``; ``rtol`` is the solver's."""
    audit_run = run_extension(params, flight, gear_ids=gear_ids, max_time=max_time, rtol=rtol)
    system = FreefallSystem(params, flight)
    sim = Simulation(system, rtol=rtol)
    released = sim.release(gear_ids)
    indices = [GEAR_IDS.index(g) for g in released]
    ends = {i: audit_run.gears[GEAR_IDS[i]].extension_time or max_time for i in indices}
    last = max(ends.values(), default=0.0)
    # a gear's last sample sits just before its lock (the lock sets its angle and speed to their locked values)
    grid = np.union1d(np.arange(0.0, last, sample_interval), [end - 1e-9 for end in ends.values()])
    totals = np.zeros((len(GEAR_IDS), len(HYDRAULIC_TERMS)))
    previous = np.zeros_like(totals)
    now = np.zeros(len(HYDRAULIC_TERMS))
    t_previous = 0.0
    for k, t in enumerate(grid):
        sim.advance_to(float(t))
        constants = sim.constants()
        rates = rig_rhs(float(t), sim.y, constants)
        for i in indices:
            if t > ends[i]:
                continue
            hydraulic_powers(sim.y, rates, constants, i, now)
            if k > 0:
                totals[i] += 0.5 * (now + previous[i]) * (t - t_previous)
            previous[i] = now
        t_previous = float(t)
    budgets = {}
    for i in indices:
        gear = audit_run.gears[GEAR_IDS[i]]
        terms = {term: gear.audit[term] for term in MECHANICAL_TERMS}
        terms["kinetic_energy"] = gear.audit["kinetic_energy"]
        terms.update(zip(HYDRAULIC_TERMS, map(float, totals[i])))
        terms["residual"] = -terms["actuator_work"] - float(totals[i].sum())
        budgets[GEAR_IDS[i]] = terms
    return budgets
