"""Model studies (no ROS): one case, envelope sweeps and restrictor optimisation.

A *case* is a parameter set plus a flight condition, run offline (:func:`freefall_sim.model.run_extension`) and
judged with the monitor's own pure check (:func:`freefall_monitor.checks.judge_gear`), so a sweep's pass/fail is
the live monitor's. Everything is reproducible: sampling is seeded and results carry the parameters' fingerprint.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from freefall_monitor.checks import DEFAULT_LIMITS, GearLimits, judge_gear
from freefall_sim.model import FlightCondition, load_parameters, run_extension
from freefall_sim.names import GEAR_IDS

QUANTITIES = ("extension_time", "kinetic_energy_at_lock", "peak_pressure", "peak_angular_velocity")
# Sweep axes: flight-condition fields, plus the fluid temperature (a parameter).
AXES = {"airspeed": "true_airspeed", "altitude": "pressure_altitude", "roll": "roll", "pitch": "pitch",
        "aoa": "angle_of_attack", "load_factor": "normal_load_factor", "temperature": "fluid.temperature"}
STUDY_RTOL = 1e-5  # tighter than a single run's default: optimisation differentiates the results
STUDY_ATOL_SCALE = 0.01


class StudyError(ValueError):
    """A study that cannot run (the message says which input and why)."""


@dataclass(frozen=True)
class CaseSpec:
    """One case: parameter overrides and flight-condition fields (SI, radians)."""

    overrides: tuple[tuple[str, float], ...] = ()
    flight: tuple[tuple[str, float], ...] = ()


def evaluate_case(spec: CaseSpec, params_file: str | None = None, base_overrides: Mapping[str, object] | None = None,
                  limits: Mapping[str, GearLimits] | None = None, rtol: float = STUDY_RTOL,
                  atol_scale: float = STUDY_ATOL_SCALE, gear_ids: Sequence[str] = GEAR_IDS) -> dict:
    """Run one case; returns ``{"inputs", "gears": {gear: {quantities..., locked, passed, detail}}}``."""
    limits = limits or DEFAULT_LIMITS
    params = load_parameters(params_file, {**(base_overrides or {}), **dict(spec.overrides)})
    flight = FlightCondition(**{**FlightCondition.nominal(params).as_dict(), **dict(spec.flight)})
    horizon = max(limits[g].max_extension_time for g in gear_ids) + 1.0
    result = run_extension(params, flight, gear_ids=gear_ids, max_time=horizon, rtol=rtol, atol_scale=atol_scale)
    gears = {}
    for gear_id in gear_ids:
        gear = result.gears[gear_id]
        if gear.locked:
            verdict = judge_gear(gear_id, limits[gear_id], 0.0, gear.extension_time, gear.extension_time,
                                 gear.kinetic_energy_at_lock, gear.peak_angular_velocity, gear.peak_pressure)
        else:
            verdict = judge_gear(gear_id, limits[gear_id], 0.0, None, horizon, 0.0, gear.peak_angular_velocity,
                                 gear.peak_pressure)
        gears[gear_id] = {**gear.summary(), "passed": verdict.passed, "detail": verdict.detail}
    return {"inputs": {"overrides": dict(spec.overrides), "flight": dict(spec.flight)}, "gears": gears,
            "fingerprint": params.fingerprint()}


# ----- sweeps ------------------------------------------------------------------------------------------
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
    points = int(values[2]) if len(values) == 3 else 3
    if low > high:
        raise StudyError(f"axis {name}: empty range [{low:g}, {high:g}] (low above high)")
    if points < 1 or points > 1000:
        raise StudyError(f"axis {name}: POINTS {points} allowed 1..1000")
    if degrees and name in ("roll", "pitch", "aoa"):
        low, high = math.radians(low), math.radians(high)
    _check_axis_range(name, low, high)
    return Axis(name, low, high, points)


def _check_axis_range(name: str, low: float, high: float) -> None:
    from freefall_sim.model import load_nominal
    from freefall_sim.model.flight import flight_condition_ranges

    target = AXES[name]
    if target.startswith("fluid."):
        param = load_nominal()[target]
        allowed = (param.minimum, param.maximum, param.unit)
    else:
        allowed = flight_condition_ranges()[target]
    if low < allowed[0] or high > allowed[1]:
        raise StudyError(f"axis {name}: [{low:g}, {high:g}] leaves the allowed [{allowed[0]:g}, {allowed[1]:g}] "
                         f"{allowed[2]}")


def case_of(values: Mapping[str, float]) -> CaseSpec:
    """A case from axis values."""
    overrides, flight = [], []
    for name, value in values.items():
        target = AXES[name]
        (overrides if target.startswith("fluid.") else flight).append((target, float(value)))
    return CaseSpec(tuple(overrides), tuple(flight))


def grid_cases(axes: Sequence[Axis]) -> list[dict[str, float]]:
    """Every combination of the axes' grid points."""
    mesh = np.meshgrid(*[a.grid() for a in axes], indexing="ij")
    return [{a.name: float(m.flat[i]) for a, m in zip(axes, mesh)} for i in range(mesh[0].size)]


def lhs_cases(axes: Sequence[Axis], count: int, seed: int) -> list[dict[str, float]]:
    """``count`` Latin-hypercube samples over the axes' ranges (scipy.stats.qmc, seeded)."""
    from scipy.stats import qmc

    sample = qmc.LatinHypercube(d=len(axes), seed=seed).random(count)
    scaled = qmc.scale(sample, [a.low for a in axes], [a.high for a in axes]) if axes else sample
    return [{a.name: float(row[j]) for j, a in enumerate(axes)} for row in scaled]


@dataclass
class SweepResult:
    cases: list[dict]  # axis values + evaluate_case output
    fingerprint: str


def run_sweep(points: Sequence[dict[str, float]], *, params_file: str | None = None,
              overrides: Mapping[str, object] | None = None, limits: Mapping[str, GearLimits] | None = None,
              workers: int = 0, scheduler: str | None = None,
              progress: Callable[[int, int], None] | None = None) -> SweepResult:
    """Evaluate every case: serially (workers=1), on local processes (workers>1 or 0 = every core), or on the
    Dask cluster at ``scheduler``. The results are in the order of ``points`` whichever way they ran."""
    import functools
    import os

    from freefall_sim.model.simulation import DEFAULT_RTOL

    specs = [case_of(p) for p in points]
    # the model's default tolerances: each case is then exactly what `freefall simulate` gives for it
    job = functools.partial(evaluate_case, params_file=params_file, base_overrides=dict(overrides or {}),
                            limits=dict(limits or DEFAULT_LIMITS), rtol=DEFAULT_RTOL, atol_scale=1.0)
    total, done = len(specs), 0
    results: list[dict | None] = [None] * total

    def finished(index: int, value: dict) -> None:
        nonlocal done
        results[index] = {"values": points[index], **value}
        done += 1
        if progress:
            progress(done, total)

    if scheduler:
        from dask.distributed import Client, as_completed

        with Client(scheduler) as client:
            futures = {client.submit(job, spec, pure=False): i for i, spec in enumerate(specs)}
            for future in as_completed(futures):
                finished(futures[future], future.result())
    elif workers == 1 or total <= 1:
        for i, spec in enumerate(specs):
            finished(i, job(spec))
    else:
        from concurrent.futures import ProcessPoolExecutor, as_completed as local_completed

        with ProcessPoolExecutor(max_workers=workers or os.cpu_count()) as pool:
            futures = {pool.submit(job, spec): i for i, spec in enumerate(specs)}
            for future in local_completed(futures):
                finished(futures[future], future.result())
    fingerprint = load_parameters(params_file, dict(overrides or {})).fingerprint()
    return SweepResult([r for r in results if r is not None], fingerprint)


def worst_cases(result: SweepResult, limits: Mapping[str, GearLimits] | None = None) -> dict:
    """Per gear: the slowest case, the hardest and softest lock, and the smallest margins to the limits."""
    limits = limits or DEFAULT_LIMITS
    summary = {}
    for gear_id in result.cases[0]["gears"]:
        rows = [(c["values"], c["gears"][gear_id]) for c in result.cases]
        locked = [(v, g) for v, g in rows if g["locked"]]
        entry = {"cases": len(rows), "failed": sum(not g["passed"] for _, g in rows),
                 "not_locked": [v for v, g in rows if not g["locked"]][:10]}
        if locked:
            slow = max(locked, key=lambda r: r[1]["extension_time"])
            hard = max(locked, key=lambda r: r[1]["kinetic_energy_at_lock"])
            soft = min(locked, key=lambda r: r[1]["kinetic_energy_at_lock"])
            lim = limits[gear_id]
            entry.update({
                "slowest": {"values": slow[0], "extension_time": slow[1]["extension_time"],
                            "margin_to_max_extension_time": lim.max_extension_time - slow[1]["extension_time"]},
                "hardest_lock": {"values": hard[0], "kinetic_energy_at_lock": hard[1]["kinetic_energy_at_lock"],
                                 "margin_to_lock_energy_max": lim.lock_energy_max - hard[1]["kinetic_energy_at_lock"]},
                "softest_lock": {"values": soft[0], "kinetic_energy_at_lock": soft[1]["kinetic_energy_at_lock"],
                                 "margin_to_lock_energy_min": soft[1]["kinetic_energy_at_lock"] - lim.lock_energy_min},
            })
        summary[gear_id] = entry
    return summary


# ----- optimisation ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Variable:
    key: str  # parameter key
    low: float
    high: float
    initial: float


@dataclass(frozen=True)
class Constraint:
    """``measure(result) <= bound`` (sense "max") or ``>= bound`` (sense "min")."""

    measure: str  # "<gear>.<quantity>" or "max(<quantity>)" / "min(<quantity>)" over the released gears
    sense: str  # "max" | "min"
    bound: float

    def margin(self, value: float) -> float:
        """>= 0 when satisfied."""
        return self.bound - value if self.sense == "max" else value - self.bound


def measure_value(measure: str, gears: Mapping[str, dict]) -> float:
    """The value of a measure on a case's gears; an unlocked gear's time and energy count as infinite/zero."""
    def value(gear: dict, quantity: str) -> float:
        if quantity not in QUANTITIES:
            raise StudyError(f"measure {measure!r}: quantity {quantity!r}; allowed {', '.join(QUANTITIES)}")
        if not gear["locked"] and quantity == "extension_time":
            return 1e3  # never locked: far beyond any bound
        if not gear["locked"] and quantity == "kinetic_energy_at_lock":
            return 0.0
        return float(gear[quantity])
    if measure.startswith(("max(", "min(")) and measure.endswith(")"):
        quantity = measure[4:-1]
        values = [value(g, quantity) for g in gears.values()]
        return max(values) if measure.startswith("max(") else min(values)
    gear_id, _, quantity = measure.partition(".")
    if gear_id not in gears:
        raise StudyError(f"measure {measure!r}: gear {gear_id!r} is not in the study ({', '.join(gears)})")
    return value(gears[gear_id], quantity)


@dataclass
class Study:
    """What to optimise."""

    variables: list[Variable]
    objective: str  # a measure, minimised
    constraints: list[Constraint]
    gear_ids: tuple[str, ...] = ("nose_gear",)
    params_file: str | None = None
    overrides: dict[str, object] = field(default_factory=dict)
    flight: dict[str, float] = field(default_factory=dict)


def paper_study() -> Study:
    """The paper's Section 5 setup on this rig: the nose gear's two restrictors in [0.5, 4] mm from 3.2 mm,
    minimising its lock energy while it stays within [5, 100] J and the extension within 7.5 s."""
    return Study(
        variables=[Variable("nose_gear.restrictor_extend_diameter", 0.5e-3, 4.0e-3, 3.2e-3),
                   Variable("nose_gear.restrictor_retract_diameter", 0.5e-3, 4.0e-3, 3.2e-3)],
        objective="nose_gear.kinetic_energy_at_lock",
        constraints=[Constraint("nose_gear.kinetic_energy_at_lock", "min", 5.0),
                     Constraint("nose_gear.kinetic_energy_at_lock", "max", 100.0),
                     Constraint("nose_gear.extension_time", "max", 7.5)])


def validate_study(study: Study) -> None:
    """Refuse unknown parameters, empty bounds, initial points outside them, bad measures (StudyError)."""
    from freefall_sim.model import ParameterError, load_nominal

    nominal = load_nominal()
    if not study.variables:
        raise StudyError("a study needs at least one variable")
    for v in study.variables:
        if v.key not in nominal:
            raise StudyError(f"variable {v.key}: unknown parameter")
        p = nominal[v.key]
        if not isinstance(p.value, float):
            raise StudyError(f"variable {v.key}: not a number ({p.allowed})")
        if not v.low < v.high:
            raise StudyError(f"variable {v.key}: empty bounds [{v.low:g}, {v.high:g}]")
        if v.low < p.minimum or v.high > p.maximum:
            raise StudyError(f"variable {v.key}: bounds [{v.low:g}, {v.high:g}] leave the parameter's allowed "
                             f"{p.allowed}")
        if not v.low <= v.initial <= v.high:
            raise StudyError(f"variable {v.key}: initial {v.initial:g} outside [{v.low:g}, {v.high:g}]")
    sample = {g: {q: 1.0 for q in QUANTITIES} | {"locked": True} for g in study.gear_ids}
    for measure in [study.objective] + [c.measure for c in study.constraints]:
        measure_value(measure, sample)
    bounds: dict[str, list[float]] = {}
    for c in study.constraints:
        if c.sense not in ("min", "max"):
            raise StudyError(f"constraint on {c.measure}: sense {c.sense!r}, allowed min, max")
        bounds.setdefault(c.measure, [-math.inf, math.inf])
        if c.sense == "min":
            bounds[c.measure][0] = max(bounds[c.measure][0], c.bound)
        else:
            bounds[c.measure][1] = min(bounds[c.measure][1], c.bound)
    for measure, (low, high) in bounds.items():
        if low > high:
            raise StudyError(f"constraints on {measure} are infeasible: at least {low:g} and at most {high:g}")
    try:
        load_parameters(study.params_file, study.overrides)
    except ParameterError as err:
        raise StudyError(str(err)) from None


@dataclass
class OptimizationResult:
    iterations: list[dict]  # per iteration: variables, objective, constraint values
    evaluations: int
    optimum: dict[str, float]
    initial: dict
    final: dict
    success: bool
    message: str


def optimize(study: Study, *, initial: Sequence[float] | None = None, max_iterations: int = 40,
             callback: Callable[[dict], None] | None = None) -> OptimizationResult:
    """SLSQP on the study (variables scaled to [0, 1]; forward-difference gradients of the model's results)."""
    from scipy.optimize import minimize

    validate_study(study)
    lows = np.array([v.low for v in study.variables])
    spans = np.array([v.high - v.low for v in study.variables])
    start = np.array(initial if initial is not None else [v.initial for v in study.variables], dtype=float)
    cache: dict[tuple, dict] = {}

    def run(x: np.ndarray) -> dict:
        key = tuple(np.round(x, 12))
        if key not in cache:
            values = lows + spans * np.clip(x, 0.0, 1.0)
            spec = CaseSpec(tuple((v.key, float(val)) for v, val in zip(study.variables, values)),
                            tuple(study.flight.items()))
            cache[key] = evaluate_case(spec, study.params_file, study.overrides, gear_ids=study.gear_ids)["gears"]
        return cache[key]

    scale = max(abs(measure_value(study.objective, run((start - lows) / spans))), 1e-9)

    def objective(x: np.ndarray) -> float:
        return measure_value(study.objective, run(x)) / scale

    constraints = [{"type": "ineq", "fun": (lambda x, c=c: c.margin(measure_value(c.measure, run(x)))
                                           / max(abs(c.bound), 1e-9))} for c in study.constraints]
    iterations: list[dict] = []

    def record(x: np.ndarray) -> None:
        gears = run(x)
        row = {"iteration": len(iterations), "variables": dict(zip((v.key for v in study.variables),
                                                                     (lows + spans * x).tolist())),
               "objective": measure_value(study.objective, gears),
               "constraints": {f"{c.measure} {'<=' if c.sense == 'max' else '>='} {c.bound:g}":
                               measure_value(c.measure, gears) for c in study.constraints}}
        iterations.append(row)
        if callback:
            callback(row)

    x0 = (start - lows) / spans
    record(x0)
    outcome = minimize(objective, x0, method="SLSQP", bounds=[(0.0, 1.0)] * len(x0), constraints=constraints,
                       callback=record, options={"maxiter": max_iterations, "ftol": 1e-6, "eps": 1e-4})
    best = np.clip(outcome.x, 0.0, 1.0)
    if not iterations or iterations[-1]["variables"] != dict(zip((v.key for v in study.variables),
                                                                 (lows + spans * best).tolist())):
        record(best)
    final = run(best)
    margins = {f"{c.measure} {'<=' if c.sense == 'max' else '>='} {c.bound:g}":
               c.margin(measure_value(c.measure, final)) for c in study.constraints}
    return OptimizationResult(
        iterations=iterations, evaluations=len(cache),
        optimum=dict(zip((v.key for v in study.variables), (lows + spans * best).tolist())),
        initial={"objective": iterations[0]["objective"], "gears": run(x0)},
        final={"objective": measure_value(study.objective, final), "gears": final, "margins": margins},
        success=bool(outcome.success) and all(m >= -1e-6 * max(1.0, abs(c.bound))
                                              for m, c in zip(margins.values(), study.constraints)),
        message=str(outcome.message))


def iteration_series(study: Study, variables: Iterable[dict], gear_id: str = "nose_gear") -> list[dict]:
    """Kinetic-energy time series of ``gear_id`` at each iteration's design (for the paper's Figure 8)."""
    out = []
    for row in variables:
        params = load_parameters(study.params_file, {**study.overrides, **row})
        flight = FlightCondition(**{**FlightCondition.nominal(params).as_dict(), **study.flight})
        result = run_extension(params, flight, gear_ids=study.gear_ids, sample_interval=0.02,
                               max_time=DEFAULT_LIMITS[gear_id].max_extension_time + 1)
        out.append({"time": result.series["time"], "kinetic_energy": result.series[f"{gear_id}.kinetic_energy"]})
    return out


def parse_constraint(text: str) -> Constraint:
    """``MEASURE<=VALUE`` or ``MEASURE>=VALUE`` -> Constraint."""
    for op, sense in (("<=", "max"), (">=", "min")):
        if op in text:
            measure, _, value = text.partition(op)
            try:
                return Constraint(measure.strip(), sense, float(value))
            except ValueError:
                break
    raise StudyError(f"constraint {text!r}: expected MEASURE<=VALUE or MEASURE>=VALUE, e.g. "
                     "'max(extension_time)<=10' or 'nose_gear.kinetic_energy_at_lock>=5'")


def parse_variable(text: str) -> Variable:
    """``KEY=LOW:HIGH[:INITIAL]`` (SI units) -> Variable (initial defaults to the nominal value)."""
    from freefall_sim.model import load_nominal

    key, sep, spec = text.partition("=")
    try:
        values = [float(v) for v in spec.split(":")]
    except ValueError:
        values = []
    if not sep or len(values) not in (2, 3):
        raise StudyError(f"variable {text!r}: expected KEY=LOW:HIGH[:INITIAL]")
    key = key.strip()
    nominal = load_nominal()
    if key not in nominal:
        raise StudyError(f"variable {key}: unknown parameter")
    initial = values[2] if len(values) == 3 else nominal.number(key)
    return Variable(key, values[0], values[1], initial)


def load_study(path: str) -> Study:
    """A study YAML: ``variables: {KEY: [LOW, HIGH, INITIAL?]}``, ``minimize: MEASURE``,
    ``constraints: ["MEASURE<=V", ...]``, optional ``gears`` (released, default all three), ``parameters``,
    ``flight_condition``, ``params_file``."""
    import yaml

    try:
        with open(path) as handle:
            data = yaml.safe_load(handle)
    except OSError as err:
        raise StudyError(f"{path}: cannot read: {err.strerror}") from None
    except yaml.YAMLError as err:
        raise StudyError(f"{path}: not valid YAML: {err}") from None
    if not isinstance(data, dict):
        raise StudyError(f"{path}: a study is a mapping with variables, minimize, constraints")
    unknown = set(data) - {"variables", "minimize", "constraints", "gears", "parameters", "flight_condition",
                           "params_file"}
    if unknown:
        raise StudyError(f"{path}: unknown key(s) {', '.join(sorted(unknown))}")
    variables = []
    for key, spec in (data.get("variables") or {}).items():
        if not isinstance(spec, list):
            raise StudyError(f"{path}: variables.{key}: expected [LOW, HIGH] or [LOW, HIGH, INITIAL]")
        variables.append(parse_variable(f"{key}=" + ":".join(str(v) for v in spec)))
    if "minimize" not in data:
        raise StudyError(f"{path}: needs 'minimize: MEASURE'")
    gears = tuple(data.get("gears", GEAR_IDS))
    for gear_id in gears:
        if gear_id not in GEAR_IDS:
            raise StudyError(f"{path}: gears: {gear_id!r} is not a gear id")
    study = Study(variables, str(data["minimize"]), [parse_constraint(str(c)) for c in data.get("constraints", [])],
                  gears, data.get("params_file"), dict(data.get("parameters") or {}),
                  dict(data.get("flight_condition") or {}))
    validate_study(study)
    return study
