"""The flight condition acting on the gears (the model's external inputs besides the uplock release)."""

from __future__ import annotations

import functools
import math
from dataclasses import asdict, dataclass, fields

from freefall_sim.model.params import ParameterSet, load_nominal

GROUP = "nominal_flight_condition"


@functools.lru_cache(maxsize=1)
def flight_condition_ranges() -> dict[str, tuple[float, float, str]]:
    """Allowed ``(min, max, unit)`` of each field: the ranges of the packaged parameter file's nominal
    flight condition (the one place they are defined)."""
    nominal = load_nominal()
    return {f.name: (nominal[f"{GROUP}.{f.name}"].minimum, nominal[f"{GROUP}.{f.name}"].maximum,
                     nominal[f"{GROUP}.{f.name}"].unit) for f in fields(FlightCondition)}


class FlightConditionError(ValueError):
    """A flight-condition field is NaN/inf or out of its allowed range; the message names it."""


@dataclass(frozen=True)
class FlightCondition:
    """Flight condition: SI units and radians (REP 103: roll right wing down +, pitch nose up +)."""

    true_airspeed: float = 0.0  # m/s
    pressure_altitude: float = 0.0  # m, ISA
    roll: float = 0.0  # rad
    pitch: float = 0.0  # rad
    angle_of_attack: float = 0.0  # rad
    normal_load_factor: float = 1.0  # g

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            low, high, unit = flight_condition_ranges()[f.name]
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise FlightConditionError(f"{f.name} = {value!r} is not a finite number; "
                                           f"allowed [{low:g}, {high:g}] {unit}")
            if not low <= value <= high:
                raise FlightConditionError(f"{f.name} = {value:g} {unit} is out of range; "
                                           f"allowed [{low:g}, {high:g}] {unit}")

    def as_dict(self) -> dict[str, float]:
        """Field name -> value."""
        return asdict(self)

    @classmethod
    def nominal(cls, params: ParameterSet) -> FlightCondition:
        """The parameter set's nominal flight condition."""
        return cls(**params.group(GROUP))
