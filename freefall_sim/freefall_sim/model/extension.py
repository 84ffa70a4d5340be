"""The offline emergency extension: release, integrate until every released gear is down-locked, summarise.

This is what ``freefall simulate``, the optimizer and the envelope sweep run (no ROS). Samples of the time
series are read from the solver's dense output at fixed times, so asking for a series never changes the
result.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field

from freefall_common.flight import FlightCondition
from freefall_common.gears import GEAR_IDS
from freefall_common.summary import gear_result
from freefall_sim.model.params import ParameterSet, load_nominal
from freefall_sim.model.simulation import DEFAULT_METHOD, DEFAULT_RTOL, Simulation
from freefall_sim.model.system import FreefallSystem, Phase

DEFAULT_MAX_TIME = 60.0  # s of simulated time after the release before a gear counts as not locked
SERIES_QUANTITIES = (
    "angle",
    "angular_velocity",
    "kinetic_energy",
    "extend_chamber_pressure",
    "retract_chamber_pressure",
    "extend_line_flow",
    "retract_line_flow",
)
SERIES_UNITS = {
    "angle": "rad",
    "angular_velocity": "rad/s",
    "kinetic_energy": "J",
    "extend_chamber_pressure": "Pa",
    "retract_chamber_pressure": "Pa",
    "extend_line_flow": "m^3/s",
    "retract_line_flow": "m^3/s",
}


@dataclass(frozen=True)
class GearResult:
    """One gear's extension."""

    gear_id: str
    locked: bool
    extension_time: float | None  # s, release to down-lock; None when it did not lock
    kinetic_energy_at_lock: float | None  # J
    peak_angular_velocity: float  # rad/s
    peak_pressure: float  # Pa abs, highest chamber pressure while in transit
    audit: dict[str, float]  # energy terms (J) at the lock, or at the end of the run when not locked

    def summary(self) -> dict[str, float | bool | None]:
        """The contract's per-gear JSON object."""
        return gear_result(
            locked=self.locked,
            extension_time=self.extension_time,
            kinetic_energy_at_lock=self.kinetic_energy_at_lock,
            peak_angular_velocity=self.peak_angular_velocity,
            peak_pressure=self.peak_pressure,
        )


@dataclass
class ExtensionResult:
    """The whole run: per-gear results, the optional time series, and solver statistics."""

    gears: dict[str, GearResult]
    simulated_time: float  # s, release to the end of the run
    wall_time: float  # s
    solver_steps: int
    series: dict[str, list[float]] = field(default_factory=dict)  # "time" and "<gear_id>.<quantity>"


def energy_audit(terms: dict[str, float]) -> dict[str, float]:
    """The audit with its residual: weight + drag + actuator + lock-spring work - friction loss - kinetic
    energy (J).

    ``residual_fraction`` is the residual over the work of the weight, the energy the fall starts from.
    """
    kinetic = terms["kinetic_energy"]
    residual = (
        terms["weight_work"]
        + terms["drag_work"]
        + terms["actuator_work"]
        + terms["lock_spring_work"]
        - terms["friction_loss"]
        - kinetic
    )
    scale = max(abs(terms["weight_work"]), 1e-12)
    return {**terms, "residual": residual, "residual_fraction": residual / scale}


def run_extension(
    params: ParameterSet,
    flight: FlightCondition,
    *,
    gear_ids: Sequence[str] = GEAR_IDS,
    max_time: float = DEFAULT_MAX_TIME,
    sample_interval: float | None = None,
    method: str = DEFAULT_METHOD,
    rtol: float = DEFAULT_RTOL,
    atol_scale: float = 1.0,
    hydraulics: bool = True,
    aero: bool = True,
) -> ExtensionResult:
    """Release ``gear_ids`` at t = 0 and run until all of them lock or ``max_time`` (s) passes.

    ``sample_interval`` (s) records the time series of every gear at that spacing.
    """
    started = time.perf_counter()
    system = FreefallSystem(params, flight, hydraulics=hydraulics, aero=aero)
    sim = Simulation(system, method=method, rtol=rtol, atol_scale=atol_scale)
    released = sim.release(gear_ids)
    series: dict[str, list[float]] = {}
    if sample_interval is not None:
        series["time"] = []
        for gear_id in GEAR_IDS:
            for quantity in SERIES_QUANTITIES:
                series[f"{gear_id}.{quantity}"] = []

    def record() -> None:
        series["time"].append(sim.t)
        for gear_id, out in zip(GEAR_IDS, sim.outputs()):
            for quantity in SERIES_QUANTITIES:
                series[f"{gear_id}.{quantity}"].append(getattr(out, quantity))

    def done() -> bool:
        return all(system.gears[GEAR_IDS.index(g)].phase is Phase.DOWNLOCKED for g in released)

    if sample_interval is None:
        sim.advance_to(max_time, until_locked=released)  # stops at the last lock
    else:
        record()
        k = 0
        while not done() and sim.t < max_time:
            k += 1
            sim.advance_to(min(k * sample_interval, max_time))
            record()
    locks = [lock for g in released if (lock := sim.histories[GEAR_IDS.index(g)].lock) is not None]
    end_time = max(lock.lock_time for lock in locks) if released and done() else sim.t

    gears = {}
    for index, gear_id in enumerate(GEAR_IDS):
        history = sim.histories[index]
        lock = history.lock
        audit = dict(history.audit) if history.audit is not None else sim.current_audit(index)
        gears[gear_id] = GearResult(
            gear_id=gear_id,
            locked=lock is not None,
            extension_time=lock.extension_time if lock else None,
            kinetic_energy_at_lock=lock.kinetic_energy_at_lock if lock else None,
            peak_angular_velocity=float(history.peak_angular_velocity),
            peak_pressure=float(history.peak_pressure),
            audit=energy_audit(audit),
        )
    return ExtensionResult(gears, end_time, time.perf_counter() - started, sim.steps, series)


def warm_up() -> None:
    """Load every compiled kernel of the model now, by one nominal extension (~20 ms once loaded).

    numba loads a kernel from its disk cache on the kernel's first call, tens of ms in all; a real-time node
    calls this at start so that its first release and first lock do not pay it inside a tick."""
    params = load_nominal()
    run_extension(params, params.nominal_flight(), sample_interval=1.0)  # sampled: the outputs' kernel too


def fill_cache() -> None:
    """Compile every kernel of the model into numba's disk cache (setup's step): :func:`warm_up`'s, and the two
    that only the scipy methods (their Jacobian) and the energy budget call. Left out, each was compiled anew by
    every test process that called it before the first had written it to the cache, in a clean clone's test run."""
    from freefall_sim.model.budget import energy_budget

    warm_up()
    params = load_nominal()
    flight = params.nominal_flight()
    run_extension(params, flight, method="BDF", max_time=0.05)
    energy_budget(params, flight, max_time=0.05)
