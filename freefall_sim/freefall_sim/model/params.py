"""Model parameters: the packaged YAML set (values, units, allowed ranges, sources) and its validation.

The packaged ``config/nominal.yaml`` is the one definition of every parameter: each leaf is a mapping
``{value, unit, range, source}`` (or ``{value, choices, source}`` for a word). A user's parameter file has the
same layout and may give only some keys, as full leaves or bare values; what it does not give comes from the
nominal set. Overrides (``--set KEY=VALUE``, ROS parameters) address a leaf by ``group.name``.

The ``nominal_flight_condition`` group holds the nominal flight condition's values; their units and ranges
are the flight-condition fields' own (:mod:`freefall_common.flight`), not repeated in the file.

Anything wrong is refused with a :class:`ParameterError` that names the key and the allowed range.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, replace
from difflib import get_close_matches
from pathlib import Path
from typing import Any

from freefall_common import flight, yamlfile

NOMINAL_FILE = Path(__file__).resolve().parent.parent / "config" / "nominal.yaml"
FLIGHT_GROUP = "nominal_flight_condition"


class ParameterError(ValueError):
    """A parameter file, key or value was refused; the message names the key and what is allowed."""


@dataclass(frozen=True)
class Parameter:
    """One model parameter: its value with unit, allowed range (or choices) and documented source."""

    key: str
    value: float | str
    unit: str
    source: str
    minimum: float = -math.inf  # a word (choices) has no range
    maximum: float = math.inf
    choices: tuple[str, ...] = ()
    integer: bool = False  # a count: only whole numbers are allowed

    @property
    def allowed(self) -> str:
        """The allowed values in words, for error messages and descriptors."""
        if self.choices:
            return "one of " + ", ".join(self.choices)
        whole = " (a whole number)" if self.integer else ""
        return f"[{self.minimum:g}, {self.maximum:g}] {self.unit}".rstrip() + whole

    def checked(self, value: object, origin: str, text: bool = True) -> Parameter:
        """A copy holding ``value``; raises ParameterError (naming ``origin``) when it is not allowed. With
        ``text`` a number may come as a string (``--set KEY=VALUE``); a typed source (ROS) gives numbers."""
        if self.choices:
            if not isinstance(value, str) or value not in self.choices:
                raise ParameterError(f"{origin}: {self.key} = {value!r} is not allowed; use {self.allowed}")
            return replace(self, value=value)
        if isinstance(value, str) and text:
            try:
                value = float(value)
            except ValueError:
                raise ParameterError(
                    f"{origin}: {self.key} = {value!r} is not a number; allowed {self.allowed}"
                ) from None
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(f"{origin}: {self.key} = {value!r} is not a number; allowed {self.allowed}")
        number = float(value)
        if not math.isfinite(number) or not self.minimum <= number <= self.maximum:
            raise ParameterError(
                f"{origin}: {self.key} = {number:g} {self.unit} is out of range; allowed {self.allowed}"
            )
        if self.integer and not number.is_integer():
            raise ParameterError(f"{origin}: {self.key} = {number:g} is not a whole number; allowed {self.allowed}")
        return replace(self, value=number)


class ParameterSet(Mapping[str, Parameter]):
    """An immutable, validated set of model parameters, addressed as ``group.name``."""

    def __init__(
        self,
        parameters: Mapping[str, Parameter],
        origin: str,
        *,
        layout: dict[str, list[tuple[str, str]]] | None = None,
    ) -> None:
        self._parameters = dict(parameters)
        self.origin = origin
        # prefix -> its (key, name) pairs, found once and shared by the sets with_values derives (the same keys):
        # a sweep builds a set per case, and scanning every key for each group took 3 % of a case
        self._layout: dict[str, list[tuple[str, str]]] = {} if layout is None else layout

    def __getitem__(self, key: str) -> Parameter:
        return self._parameters[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._parameters)

    def __len__(self) -> int:
        return len(self._parameters)

    def value(self, key: str) -> float | str:
        """The value of ``key``."""
        return self._parameters[key].value

    def number(self, key: str) -> float:
        """The numeric value of ``key`` (SI unit as in the file)."""
        value = self._parameters[key].value
        assert isinstance(value, float), key
        return value

    def numbers(self, prefix: str) -> dict[str, float]:
        """Values of every numeric ``prefix.name`` key, by ``name``."""
        return {name: value for name, value in self.group(prefix).items() if isinstance(value, float)}

    def group(self, prefix: str) -> dict[str, float | str]:
        """Values of every ``prefix.name`` key, by ``name``."""
        pairs = self._layout.get(prefix)
        if pairs is None:
            start = prefix + "."
            pairs = self._layout[prefix] = [(k, k[len(start) :]) for k in self._parameters if k.startswith(start)]
        return {name: self._parameters[key].value for key, name in pairs}

    def nominal_flight(self) -> flight.FlightCondition:
        """The set's nominal flight condition (the sim node's initial one, ``freefall simulate``'s default)."""
        return flight.FlightCondition(**self.numbers(FLIGHT_GROUP))

    def with_values(self, values: Mapping[str, object], origin: str, text: bool = True) -> ParameterSet:
        """A new set with ``values`` (``group.name`` -> value) applied and validated (``text``: numbers may
        come as strings)."""
        updated = dict(self._parameters)
        for key, value in values.items():
            updated[key] = self._known(key, origin).checked(value, origin, text)
        return ParameterSet(updated, origin, layout=self._layout)

    def as_dict(self) -> dict[str, float | str]:
        """Plain ``key -> value`` mapping (for JSON reports and hashing)."""
        return {k: p.value for k, p in self._parameters.items()}

    def fingerprint(self) -> str:
        """SHA-256 (hex, first 16 digits) of every value: two runs with the same fingerprint used the same
        parameters, wherever they came from."""
        text = json.dumps(self.as_dict(), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def _known(self, key: str, origin: str) -> Parameter:
        try:
            return self._parameters[key]
        except KeyError:
            near = get_close_matches(key, self._parameters, n=3)
            hint = f"; did you mean {', '.join(near)}?" if near else "; see config/nominal.yaml for the keys"
            raise ParameterError(f"{origin}: unknown parameter '{key}'{hint}") from None


def _read_yaml(path: Path) -> dict[str, Any]:
    try:
        data = yamlfile.load(path)
    except yamlfile.YamlFileError as err:
        raise ParameterError(str(err)) from None
    if not isinstance(data, dict):
        raise ParameterError(f"{path}: a parameter file is a mapping of groups (fluid, nose_gear, ...)")
    return data


def _leaves(data: dict, path: Path) -> Iterator[tuple[str, object]]:
    """``(group.name, leaf)`` of a parameter file: two levels, groups then parameters."""
    for group, members in data.items():
        if not isinstance(members, dict):
            raise ParameterError(f"{path}: '{group}' must be a mapping of parameters")
        for name, leaf in members.items():
            yield f"{group}.{name}", leaf


def _definition(key: str, leaf: object, path: Path) -> Parameter:
    """A parameter definition from a leaf of the packaged file (which must be complete)."""
    if not isinstance(leaf, dict) or "value" not in leaf or "source" not in leaf:
        raise ParameterError(f"{path}: {key} needs value and source")
    group, _, name = key.partition(".")
    if group == FLIGHT_GROUP:
        if name not in flight.BY_NAME or "unit" in leaf or "range" in leaf:
            raise ParameterError(
                f"{path}: {key}: the {FLIGHT_GROUP} group holds value and source of each "
                f"flight-condition field ({', '.join(flight.FIELD_NAMES)}); units and ranges are "
                "the fields' own"
            )
        spec = flight.BY_NAME[name]
        param = Parameter(key, leaf["value"], spec.unit, str(leaf["source"]), spec.low, spec.high)
    elif "choices" in leaf:
        param = Parameter(key, leaf["value"], "", str(leaf["source"]), choices=tuple(leaf["choices"]))
    else:
        low, high = leaf.get("range", (None, None))
        if "unit" not in leaf or low is None or high is None:
            raise ParameterError(f"{path}: {key} needs unit and range [min, max]")
        integer = bool(leaf.get("integer", False))
        param = Parameter(
            key, leaf["value"], str(leaf["unit"]), str(leaf["source"]), float(low), float(high), integer=integer
        )
    return param.checked(param.value, str(path))


@functools.lru_cache(maxsize=1)
def load_nominal() -> ParameterSet:
    """The packaged nominal parameter set (parsed once: a ParameterSet is immutable)."""
    data = _read_yaml(NOMINAL_FILE)
    return ParameterSet(
        {key: _definition(key, leaf, NOMINAL_FILE) for key, leaf in _leaves(data, NOMINAL_FILE)}, str(NOMINAL_FILE)
    )


def load_parameters(
    path: str | Path | None = None, overrides: Mapping[str, object] | None = None, overrides_origin: str = "override"
) -> ParameterSet:
    """Nominal set, updated by the file at ``path`` (if any), then by ``overrides``; all validated.

    Errors name the file, or ``overrides_origin`` (e.g. ``--set``) for an override."""
    params = load_nominal()
    if path is not None:
        path = Path(path)
        values = {}
        for key, leaf in _leaves(_read_yaml(path), path):
            known = params._known(key, str(path))
            if isinstance(leaf, dict):
                if "value" not in leaf:
                    raise ParameterError(f"{path}: {key} is a mapping without a value")
                if "unit" in leaf and str(leaf["unit"]) != known.unit:
                    raise ParameterError(
                        f"{path}: {key} is given in {leaf['unit']!r}; "
                        f"the model takes {known.unit!r} (no unit conversion is done)"
                    )
                leaf = leaf["value"]
            values[key] = leaf
        params = params.with_values(values, str(path))
    if overrides:
        params = params.with_values(overrides, overrides_origin)
    return params


def parse_assignment(text: str) -> tuple[str, str]:
    """``'group.name=value'`` -> ``('group.name', 'value')``; raises ParameterError otherwise."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip() or not value.strip():
        raise ParameterError(f"--set {text!r}: expected KEY=VALUE, e.g. fluid.temperature=-20")
    return key.strip(), value.strip()
