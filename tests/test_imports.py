"""Every module of every package imports (a broken import must fail here, not in a node at start)."""

import importlib
import os
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(os.environ["FREEFALL_ROOT"])
PACKAGES = ["freefall_common", "freefall_sim", "freefall_monitor", "freefall_studies", "freefall_rig"]
MODULES = [
    info.name
    for package in PACKAGES
    for info in pkgutil.walk_packages([str(ROOT / package / package)], prefix=f"{package}.")
] + [f"freefall_cli.{info.name}" for info in pkgutil.iter_modules([str(ROOT / "scripts" / "freefall_cli")])]


@pytest.mark.parametrize("module", MODULES)
def test_module_imports(module):
    importlib.import_module(module)


def test_the_model_package_gives_each_name_from_the_module_that_defines_it():
    import freefall_sim.model as model

    for name in model.__all__:
        assert getattr(model, name) is getattr(importlib.import_module(model._MODULES[name]), name)
    with pytest.raises(AttributeError, match="has no attribute 'nope'"):
        model.nope  # noqa: B018 - the lookup is the test


@pytest.mark.parametrize(
    ("argv", "compiled"),
    [
        (["simulate", "--set", "fluid.temperature=500"], False),  # a value out of its range: told at once
        (["simulate", "--params", "no-such-file.yaml"], False),
        (["simulate", "--set", "nose_gear.actuator_rod_diameter=0.09"], True),  # the cross-check builds the model
    ],
)
def test_a_bad_parameter_value_is_refused_before_the_compiled_model_is_imported(argv, compiled):
    """The refusal of a value out of range takes a third of a second, not the second that importing numba
    and the model's compiled modules adds (what the model package's lazy names are for)."""
    code = (
        "import sys; from freefall_cli.__main__ import main; "
        f"status = main({argv!r}); print(status, 'numba' in sys.modules)"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert result.stdout.split() == ["2", str(compiled)], result.stderr
