"""Envelope sweeps (no ROS): grids and Latin hypercubes over the flight condition and the fluid temperature,
run serially, on local processes or on a Dask cluster; reproducible (seeded, fingerprinted)."""

from __future__ import annotations

import math
import os
import signal
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from freefall_common.flight import FLIGHT_FIELDS
from freefall_common.gears import DEFAULT_LIMITS
from freefall_common.limits import GearLimits
from freefall_common.processes import end_with
from freefall_sim.model import load_parameters
from freefall_studies.cases import CaseSpec, StudyError, evaluate_case

# Sweep axes: the flight-condition fields by their short names, plus the fluid temperature (a parameter).
AXES: dict[str, str] = {f.short: f.name for f in FLIGHT_FIELDS} | {"temperature": "fluid.temperature"}
ANGLE_AXES = frozenset(f.short for f in FLIGHT_FIELDS if f.angle)  # radians; degrees on the command line


@dataclass(frozen=True)
class Axis:
    """One sweep dimension: a name of :data:`AXES`, its range (SI; roll/pitch/aoa in rad) and grid points."""

    name: str
    low: float
    high: float
    points: int = 3

    def grid(self) -> np.ndarray:
        return np.linspace(self.low, self.high, self.points) if self.points > 1 else np.array([self.low])


def parse_axis(text: str, degrees: bool = True) -> Axis:
    """``NAME=LOW:HIGH[:POINTS]`` (roll/pitch/aoa in degrees on the command line) -> Axis."""
    name, sep, spec = text.partition("=")
    name = name.strip().replace("-", "_").removesuffix("_deg")
    if not sep or name not in AXES:
        raise StudyError(f"axis {text!r}: expected NAME=LOW:HIGH[:POINTS] with NAME one of {', '.join(AXES)}")
    parts = spec.split(":")
    try:
        values = [float(v) for v in parts]
    except ValueError:
        raise StudyError(f"axis {text!r}: LOW, HIGH and POINTS must be numbers") from None
    if len(values) not in (2, 3) or not all(math.isfinite(v) for v in values):
        raise StudyError(f"axis {text!r}: expected NAME=LOW:HIGH[:POINTS]")
    low, high = values[0], values[1]
    if len(values) == 3 and not values[2].is_integer():
        raise StudyError(f"axis {name}: POINTS {values[2]:g} is not a whole number")
    points = int(values[2]) if len(values) == 3 else 3
    if low > high:
        raise StudyError(f"axis {name}: empty range [{low:g}, {high:g}] (low above high)")
    if points < 1 or points > 1000:
        raise StudyError(f"axis {name}: POINTS {points} allowed 1..1000")
    if degrees and name in ANGLE_AXES:
        low, high = math.radians(low), math.radians(high)
    _check_axis_range(name, low, high)
    return Axis(name, low, high, points)


def _check_axis_range(name: str, low: float, high: float) -> None:
    from freefall_sim.model import load_nominal

    param = load_nominal()[AXES[name] if AXES[name].startswith("fluid.") else f"nominal_flight_condition.{AXES[name]}"]
    if low < param.minimum or high > param.maximum:
        raise StudyError(f"axis {name}: [{low:g}, {high:g}] leaves the allowed {param.allowed}")


def case_of(values: Mapping[str, float]) -> CaseSpec:
    """A case from axis values."""
    overrides: list[tuple[str, float]] = []
    flight: list[tuple[str, float]] = []
    for name, value in values.items():
        target = AXES[name]
        (overrides if target.startswith("fluid.") else flight).append((target, float(value)))
    return CaseSpec(tuple(overrides), tuple(flight))


def _distinct(axes: Sequence[Axis]) -> None:
    """StudyError naming an axis given twice (its cases would repeat, or the later range replace the first)."""
    seen: set[str] = set()
    for axis in axes:
        if axis.name in seen:
            raise StudyError(f"axis {axis.name}: given twice")
        seen.add(axis.name)


def grid_cases(axes: Sequence[Axis]) -> list[dict[str, float]]:
    """Every combination of the axes' grid points."""
    _distinct(axes)
    mesh = np.meshgrid(*[a.grid() for a in axes], indexing="ij")
    return [{a.name: float(m.flat[i]) for a, m in zip(axes, mesh)} for i in range(mesh[0].size)]


def lhs_cases(axes: Sequence[Axis], count: int, seed: int) -> list[dict[str, float]]:
    """``count`` Latin-hypercube samples over the axes' ranges (scipy.stats.qmc, seeded)."""
    from scipy.stats import qmc

    _distinct(axes)
    sample = qmc.LatinHypercube(d=len(axes), seed=seed).random(count)
    scaled = qmc.scale(sample, [a.low for a in axes], [a.high for a in axes]) if axes else sample
    return [{a.name: float(row[j]) for j, a in enumerate(axes)} for row in scaled]


@dataclass
class SweepResult:
    cases: list[dict[str, Any]]  # axis values + evaluate_case output
    fingerprint: str


BATCHES_PER_SLOT = 4  # batches per worker slot: few enough to amortise each task's cost, enough to balance
MAX_BATCH = 200  # cases per batch at most (progress stays live, a lost worker costs little)


def batched(specs: Sequence[CaseSpec], slots: int) -> list[tuple[int, list[CaseSpec]]]:
    """``(index of the first case, cases)`` batches: ~BATCHES_PER_SLOT per worker slot, in order."""
    size = max(1, min(MAX_BATCH, -(-len(specs) // (slots * BATCHES_PER_SLOT))))
    return [(first, list(specs[first : first + size])) for first in range(0, len(specs), size)]


def evaluate_batch(job: Callable[[CaseSpec], dict], specs: list[CaseSpec]) -> list[dict]:
    """Run a batch of cases in one task (a worker process or a Dask task)."""
    return [job(spec) for spec in specs]


def _start_worker(parent: int) -> None:
    """A local worker's initializer. The kernel kills the worker when the process that started it ends, however
    that ends (SIGTERM, SIGKILL, a crash): a killed sweep's workers lived on for good, idle, each holding the
    pool's pipes open for the others (none ever reads an end of file) and the model's ~0.5 GB. Ctrl-C is the
    parent's to handle (it stops the workers): in a worker it would end the case it runs, or print a traceback."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    end_with(parent)


def run_sweep(
    points: Sequence[dict[str, float]],
    *,
    params_file: str | None = None,
    overrides: Mapping[str, object] | None = None,
    limits: Mapping[str, GearLimits] | None = None,
    workers: int = 0,
    scheduler: str | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> SweepResult:
    """Evaluate every case: serially (workers=1), on local processes (workers>1 or 0 = every core), or on the
    Dask cluster at ``scheduler``. The results are in the order of ``points`` whichever way they ran.

    Local worker processes end with the thread that starts them (this one): call it from a thread that outlives
    the sweep."""
    import functools

    from freefall_sim.model.simulation import DEFAULT_RTOL

    specs = [case_of(p) for p in points]
    # the model's default tolerances: each case is then exactly what `freefall simulate` gives for it
    job = functools.partial(
        evaluate_case,
        params_file=params_file,
        base_overrides=dict(overrides or {}),
        limits=dict(limits or DEFAULT_LIMITS),
        rtol=DEFAULT_RTOL,
        atol_scale=1.0,
    )
    total, done = len(specs), 0
    results: list[dict | None] = [None] * total

    def finished(first: int, values: list[dict]) -> None:
        nonlocal done
        for offset, value in enumerate(values):
            results[first + offset] = {"values": points[first + offset], **value}
        done += len(values)
        if progress:
            progress(done, total)

    if scheduler:
        from dask.distributed import Client, as_completed

        try:
            client = Client(scheduler)
        except (OSError, ValueError, TypeError) as err:  # unreachable (after Dask's connect timeout), or no address
            raise StudyError(f"--scheduler {scheduler}: cannot connect ({err})") from None
        with client:
            slots = sum(client.nthreads().values()) or 1
            batches = batched(specs, slots)
            futures = {client.submit(evaluate_batch, job, batch, pure=False): first for first, batch in batches}
            for future in as_completed(futures):
                finished(futures[future], future.result())
    elif workers == 1 or total <= 1:
        for i, spec in enumerate(specs):
            finished(i, [job(spec)])
    else:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor
        from concurrent.futures import as_completed as local_completed

        processes = workers or os.cpu_count() or 1
        others = set(multiprocessing.active_children())
        pool = ProcessPoolExecutor(processes, initializer=_start_worker, initargs=(os.getpid(),))
        try:
            submitted = {pool.submit(evaluate_batch, job, batch): first for first, batch in batched(specs, processes)}
            for done_batch in local_completed(submitted):
                finished(submitted[done_batch], done_batch.result())
        except BaseException:  # Ctrl-C, or a case that raised: the cases not run yet are not run
            # (leaving the pool's block would wait for every case submitted: Ctrl-C ran the whole sweep on)
            pool.shutdown(wait=False, cancel_futures=True)
            for worker in set(multiprocessing.active_children()) - others:
                worker.kill()
            raise
        pool.shutdown()
    fingerprint = load_parameters(params_file, dict(overrides or {})).fingerprint()
    return SweepResult([r for r in results if r is not None], fingerprint)


def worst_cases(result: SweepResult, limits: Mapping[str, GearLimits] | None = None) -> dict:
    """Per gear: the slowest case, the hardest and softest lock, and the smallest margins to the limits."""
    limits = limits or DEFAULT_LIMITS
    summary = {}
    for gear_id in result.cases[0]["gears"]:
        rows = [(c["values"], c["gears"][gear_id]) for c in result.cases]
        locked = [(v, g) for v, g in rows if g["locked"]]
        entry = {
            "cases": len(rows),
            "failed": sum(not g["passed"] for _, g in rows),
            "not_locked": [v for v, g in rows if not g["locked"]][:10],
        }
        if locked:
            slow = max(locked, key=lambda r: r[1]["extension_time"])
            hard = max(locked, key=lambda r: r[1]["kinetic_energy_at_lock"])
            soft = min(locked, key=lambda r: r[1]["kinetic_energy_at_lock"])
            lim = limits[gear_id]
            entry.update(
                {
                    "slowest": {
                        "values": slow[0],
                        "extension_time": slow[1]["extension_time"],
                        "margin_to_max_extension_time": lim.max_extension_time - slow[1]["extension_time"],
                    },
                    "hardest_lock": {
                        "values": hard[0],
                        "kinetic_energy_at_lock": hard[1]["kinetic_energy_at_lock"],
                        "margin_to_lock_energy_max": lim.lock_energy_max - hard[1]["kinetic_energy_at_lock"],
                    },
                    "softest_lock": {
                        "values": soft[0],
                        "kinetic_energy_at_lock": soft[1]["kinetic_energy_at_lock"],
                        "margin_to_lock_energy_min": soft[1]["kinetic_energy_at_lock"] - lim.lock_energy_min,
                    },
                }
            )
        summary[gear_id] = entry
    return summary
