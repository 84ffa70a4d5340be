"""Restrictor (or any parameter) optimisation of the model (no ROS), on measures of a case's gears.

Two methods (``METHODS``):

- ``feasibility``: the paper's way, Simulink Response Optimization's Signal Constraint. It bounds the response
  (here: the lock energy between a lower and an upper bound, and the extension time) and moves the design by
  gradient steps on the constraint violation from the initial design, stopping at the first design that meets
  every bound. The objective is only reported.
- ``minimize``: SLSQP, the lowest objective the constraints allow (the true optimum).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from freefall_common import yamlfile
from freefall_common.gears import DEFAULT_LIMITS, GEAR_IDS
from freefall_sim.model import cross_check, load_parameters, run_extension
from freefall_studies.cases import QUANTITIES, CaseSpec, StudyError, evaluate_case

METHODS = ("feasibility", "minimize")
PAPER_RESTRICTORS = ("nose_gear.restrictor_extend_diameter", "nose_gear.restrictor_retract_diameter")
# The paper's Signal Constraint bounds are not published; its search stops on the upper bound, and it reports
# 11.7 % less lock energy, so the study puts the upper bound there. The lower bound is the energy the lock needs
# (the monitor's nose limit); the time bound is the paper's "lateral bound", here 9 % above the nominal 6.86 s.
PAPER_ENERGY_FRACTION = 1.0 - 0.117  # upper bound on the lock energy, of the initial design's
PAPER_TIME_BOUND = 7.5  # s
FEASIBILITY_INSIDE = 5e-4  # each step aims this far (relative) inside the bounds it violates
FEASIBILITY_STEP = 1e-4  # forward-difference step of the gradient, in units of each variable's span


@dataclass(frozen=True)
class Variable:
    """A design variable: ``key``, and every ``tied`` key with it, take one value in [low, high]."""

    key: str  # parameter key
    low: float
    high: float
    initial: float
    tied: tuple[str, ...] = ()  # further parameter keys that always take the same value

    @property
    def keys(self) -> tuple[str, ...]:
        """Every parameter the variable sets."""
        return (self.key, *self.tied)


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
    method: str = "minimize"  # one of METHODS


def paper_study(tied: bool = True) -> Study:
    """The paper's Section 5 study on this rig: the nose gear's restrictors 1 and 2 in [0.5, 4] mm from 3.2 mm,
    a feasibility search (Signal Constraint) for a lock energy between the monitor's minimum and
    PAPER_ENERGY_FRACTION of the initial design's, with the extension within PAPER_TIME_BOUND.

    ``tied``: one diameter for both restrictors. The paper's optimum gives both the same diameter to five digits
    (0.55275 mm), which a gradient search from equal initial guesses gives when the two act as one; on this rig
    restrictor 1 feeds a cavitating chamber and has no effect of its own (docs/model.md), so untied the search
    moves restrictor 2 alone."""
    initial = 3.2e-3
    start = evaluate_case(CaseSpec(tuple((key, initial) for key in PAPER_RESTRICTORS)), gear_ids=("nose_gear",))
    initial_energy = start["gears"]["nose_gear"]["kinetic_energy_at_lock"]
    if tied:
        variables = [Variable(PAPER_RESTRICTORS[0], 0.5e-3, 4.0e-3, initial, tied=PAPER_RESTRICTORS[1:])]
    else:
        variables = [Variable(key, 0.5e-3, 4.0e-3, initial) for key in PAPER_RESTRICTORS]
    return Study(
        variables=variables,
        objective="nose_gear.kinetic_energy_at_lock",
        constraints=[
            Constraint("nose_gear.kinetic_energy_at_lock", "min", DEFAULT_LIMITS["nose_gear"].lock_energy_min),
            Constraint("nose_gear.kinetic_energy_at_lock", "max", round(PAPER_ENERGY_FRACTION * initial_energy, 4)),
            Constraint("nose_gear.extension_time", "max", PAPER_TIME_BOUND),
        ],
        method="feasibility",
    )


def validate_study(study: Study) -> None:
    """Refuse unknown parameters, empty bounds, initial points outside them, bad measures (StudyError)."""
    from freefall_sim.model import ParameterError, load_nominal

    nominal = load_nominal()
    if not study.variables:
        raise StudyError("a study needs at least one variable")
    if study.method not in METHODS:
        raise StudyError(f"method {study.method!r}: allowed {', '.join(METHODS)}")
    keys = [key for v in study.variables for key in v.keys]
    if len(set(keys)) != len(keys):
        twice = sorted(k for k in set(keys) if keys.count(k) > 1)
        raise StudyError(f"variables: a parameter appears twice ({', '.join(twice)})")
    for v in study.variables:
        for key in v.keys:
            if key not in nominal:
                raise StudyError(f"variable {key}: unknown parameter")
            p = nominal[key]
            if not isinstance(p.value, float):
                raise StudyError(f"variable {key}: not a number ({p.allowed})")
            if v.low < p.minimum or v.high > p.maximum:
                raise StudyError(
                    f"variable {key}: bounds [{v.low:g}, {v.high:g}] leave the parameter's allowed {p.allowed}"
                )
        if not v.low < v.high:
            raise StudyError(f"variable {v.key}: empty bounds [{v.low:g}, {v.high:g}]")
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
        cross_check(load_parameters(study.params_file, study.overrides))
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


def optimize(
    study: Study,
    *,
    initial: Sequence[float] | None = None,
    max_iterations: int = 40,
    callback: Callable[[dict], None] | None = None,
) -> OptimizationResult:
    """Run the study's method (variables scaled to [0, 1]; forward-difference gradients of the model's
    results)."""
    validate_study(study)
    lows = np.array([v.low for v in study.variables])
    spans = np.array([v.high - v.low for v in study.variables])
    start = np.array(initial if initial is not None else [v.initial for v in study.variables], dtype=float)
    cache: dict[tuple, dict] = {}

    def assignment(x: np.ndarray) -> dict[str, float]:
        values = lows + spans * np.clip(x, 0.0, 1.0)
        return {key: float(value) for v, value in zip(study.variables, values) for key in v.keys}

    def run(x: np.ndarray) -> dict:
        key = tuple(np.round(x, 12))
        if key not in cache:
            spec = CaseSpec(tuple(assignment(x).items()), tuple(study.flight.items()))
            cache[key] = evaluate_case(spec, study.params_file, study.overrides, gear_ids=study.gear_ids)["gears"]
        return cache[key]

    def violations(x: np.ndarray) -> np.ndarray:
        """Each constraint's violation relative to its bound (> 0 violated)."""
        gears = run(x)
        return np.array(
            [-c.margin(measure_value(c.measure, gears)) / max(abs(c.bound), 1e-9) for c in study.constraints]
        )

    iterations: list[dict] = []

    def record(x: np.ndarray) -> None:
        gears = run(x)
        row = {
            "iteration": len(iterations),
            "variables": assignment(x),
            "objective": measure_value(study.objective, gears),
            "constraints": {
                f"{c.measure} {'<=' if c.sense == 'max' else '>='} {c.bound:g}": measure_value(c.measure, gears)
                for c in study.constraints
            },
        }
        iterations.append(row)
        if callback:
            callback(row)

    x0 = (start - lows) / spans
    record(x0)
    if study.method == "feasibility":
        best, converged, message = _feasibility_search(x0, violations, max_iterations, record)
    else:
        best, converged, message = _minimize(study, x0, run, violations, max_iterations, record)
    if iterations[-1]["variables"] != assignment(best):
        record(best)
    final = run(best)
    margins = {
        f"{c.measure} {'<=' if c.sense == 'max' else '>='} {c.bound:g}": c.margin(measure_value(c.measure, final))
        for c in study.constraints
    }
    return OptimizationResult(
        iterations=iterations,
        evaluations=len(cache),
        optimum=assignment(best),
        initial={"objective": iterations[0]["objective"], "gears": run(x0)},
        final={"objective": measure_value(study.objective, final), "gears": final, "margins": margins},
        success=converged
        and all(m >= -1e-6 * max(1.0, abs(c.bound)) for m, c in zip(margins.values(), study.constraints)),
        message=message,
    )


def _minimize(
    study: Study,
    x0: np.ndarray,
    run: Callable[[np.ndarray], dict],
    violations: Callable[[np.ndarray], np.ndarray],
    max_iterations: int,
    record: Callable[[np.ndarray], None],
) -> tuple[np.ndarray, bool, str]:
    """SLSQP: the lowest objective inside the constraints."""
    from scipy.optimize import minimize

    scale = max(abs(measure_value(study.objective, run(x0))), 1e-9)
    constraints = [{"type": "ineq", "fun": (lambda x, i=i: -violations(x)[i])} for i in range(len(study.constraints))]
    outcome = minimize(
        lambda x: measure_value(study.objective, run(x)) / scale,
        x0,
        method="SLSQP",
        bounds=[(0.0, 1.0)] * len(x0),
        constraints=constraints,
        callback=record,
        options={"maxiter": max_iterations, "ftol": 1e-6, "eps": 1e-4},
    )
    return np.clip(outcome.x, 0.0, 1.0), bool(outcome.success), str(outcome.message)


def _feasibility_search(
    x0: np.ndarray,
    violations: Callable[[np.ndarray], np.ndarray],
    max_iterations: int,
    record: Callable[[np.ndarray], None],
) -> tuple[np.ndarray, bool, str]:
    """Signal-Constraint-style search: from ``x0``, Gauss-Newton steps (at most a quarter of each span) towards
    FEASIBILITY_INSIDE inside the bounds the design violates or touches, each step halved until the squared
    violation falls; stops at the first design that meets every bound."""

    def badness(r: np.ndarray) -> float:
        return float(np.sum(np.maximum(r, 0.0) ** 2))

    x = x0.copy()
    for _ in range(max_iterations):
        r = violations(x)
        if np.all(r <= 0.0):
            return x, True, "feasible: the design meets every bound"
        active = r > -FEASIBILITY_INSIDE
        jacobian = np.empty((int(active.sum()), len(x)))
        for j in range(len(x)):
            h = FEASIBILITY_STEP if x[j] + FEASIBILITY_STEP <= 1.0 else -FEASIBILITY_STEP
            shifted = x.copy()
            shifted[j] += h
            jacobian[:, j] = (violations(shifted)[active] - r[active]) / h
        step = np.linalg.lstsq(jacobian, -FEASIBILITY_INSIDE - r[active], rcond=None)[0]
        step *= min(1.0, 0.25 / max(float(np.max(np.abs(step))), 1e-12))
        length = 1.0
        while length > 1e-4:
            trial = np.clip(x + length * step, 0.0, 1.0)
            if badness(violations(trial)) < badness(r):
                break
            length /= 2.0
        else:
            return x, False, "stalled: no step along the gradient lowers the violation"
        x = trial
        record(x)
    return x, bool(np.all(violations(x) <= 0.0)), f"stopped after {max_iterations} iterations"


def iteration_series(study: Study, variables: Iterable[dict], gear_id: str = "nose_gear") -> list[dict]:
    """Kinetic-energy time series of ``gear_id`` at each iteration's design (for the paper's Figure 8)."""
    out = []
    for row in variables:
        params = load_parameters(study.params_file, {**study.overrides, **row})
        flight = params.nominal_flight().replaced(study.flight)
        result = run_extension(
            params,
            flight,
            gear_ids=study.gear_ids,
            sample_interval=0.02,
            max_time=DEFAULT_LIMITS[gear_id].max_extension_time + 1,
        )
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
    raise StudyError(
        f"constraint {text!r}: expected MEASURE<=VALUE or MEASURE>=VALUE, e.g. "
        "'max(extension_time)<=10' or 'nose_gear.kinetic_energy_at_lock>=5'"
    )


def parse_variable(text: str) -> Variable:
    """``KEY[,KEY...]=LOW:HIGH[:INITIAL]`` (SI units) -> Variable (several keys: tied to one value; initial
    defaults to the first key's nominal value)."""
    from freefall_sim.model import load_nominal

    names, sep, spec = text.partition("=")
    try:
        values = [float(v) for v in spec.split(":")]
    except ValueError:
        values = []
    if not sep or len(values) not in (2, 3):
        raise StudyError(f"variable {text!r}: expected KEY[,KEY...]=LOW:HIGH[:INITIAL]")
    keys = [k.strip() for k in names.split(",")]
    nominal = load_nominal()
    for key in keys:
        if key not in nominal:
            raise StudyError(f"variable {key}: unknown parameter")
    initial = values[2] if len(values) == 3 else nominal.number(keys[0])
    return Variable(keys[0], values[0], values[1], initial, tied=tuple(keys[1:]))


def load_study(path: str) -> Study:
    """A study YAML: ``variables: {KEY: [LOW, HIGH, INITIAL?]}`` (``"KEY1,KEY2"`` ties keys to one value),
    ``minimize: MEASURE``, ``constraints: ["MEASURE<=V", ...]``, optional ``method`` (METHODS, default
    minimize), ``gears`` (released, default all three), ``parameters``, ``flight_condition``, ``params_file``."""
    try:
        data = yamlfile.load(path)
    except yamlfile.YamlFileError as err:
        raise StudyError(str(err)) from None
    if not isinstance(data, dict):
        raise StudyError(f"{path}: a study is a mapping with variables, minimize, constraints")
    unknown = set(data) - {
        "variables",
        "minimize",
        "constraints",
        "gears",
        "parameters",
        "flight_condition",
        "params_file",
        "method",
    }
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
    study = Study(
        variables,
        str(data["minimize"]),
        [parse_constraint(str(c)) for c in data.get("constraints", [])],
        gears,
        data.get("params_file"),
        dict(data.get("parameters") or {}),
        dict(data.get("flight_condition") or {}),
        str(data.get("method", "minimize")),
    )
    validate_study(study)
    return study
