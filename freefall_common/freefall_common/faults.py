"""The fault table: every ``FaultCommand`` code, what it breaks and what its magnitude means.

A gear fault sets one field of the model's per-gear fault state (``freefall_sim.model.GearFaults``: the failure
belongs to the element it breaks); a reservoir fault acts on the shared reservoir; ``CLEAR_ALL`` clears.
Adding a fault is a ``FaultCommand`` constant, a row of :data:`FAULTS` and the element's behaviour.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

from freefall_common.gears import GEAR_IDS


class Target(Enum):
    """What a fault acts on."""

    CLEAR = "clear"  # clears faults (one gear's, or every gear's and the reservoir's)
    GEAR = "gear"  # one gear (or every gear when gear_id is empty)
    RESERVOIR = "reservoir"  # the shared reservoir (gear_id must be empty)


class FaultError(ValueError):
    """A fault command that names no fault, a wrong gear or a magnitude out of range; the message says which."""


@dataclass(frozen=True)
class Magnitude:
    """The meaning and allowed range of a fault's magnitude."""

    meaning: str
    low: float
    high: float
    low_inclusive: bool = True

    @property
    def allowed(self) -> str:
        """The range in interval notation, e.g. ``(0, 1]``."""
        return f"{'[' if self.low_inclusive else '('}{self.low:g}, {self.high:g}]"

    def admits(self, value: float) -> bool:
        """Whether ``value`` lies in the range."""
        above = value >= self.low if self.low_inclusive else value > self.low
        return above and value <= self.high


@dataclass(frozen=True)
class Fault:
    """One row of the fault table."""

    code: int  # the FaultCommand constant
    name: str  # its name in FaultCommand, scenarios and the CLI
    target: Target
    effect: str  # what fails, in words
    state: str = ""  # GEAR faults: the field of the model's GearFaults it sets
    magnitude: Magnitude | None = None  # None: the magnitude is ignored (the fault is on or off)


FAULTS: tuple[Fault, ...] = (
    Fault(
        0, "CLEAR_ALL", Target.CLEAR, "clears the gear's faults (all gears and the reservoir when `gear_id` is empty)"
    ),
    Fault(
        1,
        "UPLOCK_JAM",
        Target.GEAR,
        "the uplock stays shut: a release leaves that gear stowed (the others fall)",
        "uplock_jammed",
    ),
    Fault(
        2,
        "RESTRICTOR_CLOG",
        Target.GEAR,
        "both restrictor blocks of the gear's actuator (every path through them) keep this fraction of their area",
        "restrictor_area_fraction",
        Magnitude("area fraction kept", 0.0, 1.0, low_inclusive=False),
    ),
    Fault(
        3,
        "ACTUATOR_LEAK",
        Target.GEAR,
        "the actuator's internal and external seal leakage multiplied",
        "leakage_multiplier",
        Magnitude("leakage multiplier", 1.0, 1e6),
    ),
    Fault(
        4,
        "FRICTION_INCREASE",
        Target.GEAR,
        "the gear's friction (viscous and Coulomb) multiplied (dragging bearing, door linkage)",
        "friction_multiplier",
        Magnitude("friction multiplier", 1.0, 100.0),
    ),
    Fault(
        5,
        "DOWNLOCK_SENSOR_FAIL",
        Target.GEAR,
        "the downlock proximity sensor reports false whatever the gear does",
        "downlock_sensor_failed",
    ),
    Fault(
        6,
        "UPLOCK_SENSOR_FAIL",
        Target.GEAR,
        "the uplock proximity sensor reports false whatever the gear does",
        "uplock_sensor_failed",
    ),
    Fault(
        7,
        "RESERVOIR_PRESSURE_LOSS",
        Target.RESERVOIR,
        "loses this fraction of the reservoir's pressurisation (`gear_id` empty)",
        magnitude=Magnitude("fraction of the pressurisation lost", 0.0, 1.0),
    ),
)
BY_CODE: dict[int, Fault] = {f.code: f for f in FAULTS}
BY_NAME: dict[str, Fault] = {f.name: f for f in FAULTS}
NAMES: tuple[str, ...] = tuple(f.name for f in FAULTS)


def fault_named(name: str) -> Fault:
    """The fault called ``name``; FaultError listing the names otherwise."""
    try:
        return BY_NAME[name]
    except KeyError:
        raise FaultError(f"fault {name!r} is not a fault; allowed: {', '.join(NAMES)}") from None


def validate_fault(gear_id: str, code: int, magnitude: float) -> Fault:
    """The fault a ``FaultCommand``'s fields describe, or FaultError naming the bad field and what is allowed."""
    fault = BY_CODE.get(code)
    if fault is None:
        raise FaultError(
            f"fault {code} is not a FaultCommand constant; allowed {', '.join(f'{f.code}={f.name}' for f in FAULTS)}"
        )
    if gear_id and gear_id not in GEAR_IDS:
        raise FaultError(f"gear_id {gear_id!r} is not a gear id; allowed: {', '.join(GEAR_IDS)} (or empty = all)")
    if fault.target is Target.RESERVOIR and gear_id:
        raise FaultError(f"gear_id must be empty for {fault.name} (the reservoir is shared)")
    if isinstance(magnitude, bool) or not isinstance(magnitude, (int, float)) or not math.isfinite(magnitude):
        raise FaultError(f"magnitude {magnitude!r} is not a finite number")
    if fault.magnitude is not None and not fault.magnitude.admits(magnitude):
        raise FaultError(
            f"magnitude {magnitude:g} out of range for {fault.name} ({fault.magnitude.meaning}); "
            f"allowed {fault.magnitude.allowed}"
        )
    return fault


def markdown_table() -> str:
    """The README's fault table."""
    rows = ["| fault | what fails | magnitude |", "|---|---|---|"]
    for f in FAULTS:
        magnitude = f"{f.magnitude.meaning}, {f.magnitude.allowed}" if f.magnitude else "-"
        rows.append(f"| `{f.name}` | {f.effect} | {magnitude} |")
    return "\n".join(rows) + "\n"
