"""The free-fall model: Python (numpy/scipy) with its equations compiled by numba, no ROS.

Elements (fluid, atmosphere, orifice, tube, actuator, gear, aero) compose into a :class:`FreefallSystem`
(one ODE for the three gears and their circuit), advanced by a :class:`Simulation` (stiff solver, chunked
stepping, down-lock events). :func:`run_extension` is the offline emergency extension.

The package imports a module when one of its names is first asked for (PEP 562): parameters load and are
checked (:func:`load_parameters`) without numba, whose import alone takes 0.4 s of CPU, so a command refusing a
bad parameter answers at once; the model's modules load with the first name that needs them (:func:`cross_check`
builds the model).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the names as mypy sees them (each "as" itself: a re-export)
    from freefall_common.flight import FlightCondition as FlightCondition
    from freefall_common.flight import FlightConditionError as FlightConditionError
    from freefall_common.gears import Phase as Phase
    from freefall_sim.model.extension import ExtensionResult as ExtensionResult
    from freefall_sim.model.extension import GearResult as GearResult
    from freefall_sim.model.extension import run_extension as run_extension
    from freefall_sim.model.params import ParameterError as ParameterError
    from freefall_sim.model.params import ParameterSet as ParameterSet
    from freefall_sim.model.params import load_nominal as load_nominal
    from freefall_sim.model.params import load_parameters as load_parameters
    from freefall_sim.model.simulation import LockEvent as LockEvent
    from freefall_sim.model.simulation import Simulation as Simulation
    from freefall_sim.model.simulation import SolverError as SolverError
    from freefall_sim.model.system import FreefallSystem as FreefallSystem
    from freefall_sim.model.system import GearFaults as GearFaults
    from freefall_sim.model.system import GearOutputs as GearOutputs
    from freefall_sim.model.system import cross_check as cross_check

# each name of the package -> the module that defines it
_MODULES = {
    "ExtensionResult": "freefall_sim.model.extension",
    "FlightCondition": "freefall_common.flight",
    "FlightConditionError": "freefall_common.flight",
    "FreefallSystem": "freefall_sim.model.system",
    "GearFaults": "freefall_sim.model.system",
    "GearOutputs": "freefall_sim.model.system",
    "GearResult": "freefall_sim.model.extension",
    "LockEvent": "freefall_sim.model.simulation",
    "ParameterError": "freefall_sim.model.params",
    "ParameterSet": "freefall_sim.model.params",
    "Phase": "freefall_common.gears",
    "Simulation": "freefall_sim.model.simulation",
    "SolverError": "freefall_sim.model.simulation",
    "cross_check": "freefall_sim.model.system",
    "load_nominal": "freefall_sim.model.params",
    "load_parameters": "freefall_sim.model.params",
    "run_extension": "freefall_sim.model.extension",
}

__all__ = sorted(_MODULES)


def __getattr__(name: str) -> Any:
    """A name of :data:`__all__`, from the module that defines it (imported now if it was not), kept."""
    if name not in _MODULES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = globals()[name] = getattr(importlib.import_module(_MODULES[name]), name)
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})  # a name looked up is in both
