"""setup/setup.sh: a broken step is reported by name and leaves the rig marked not ready."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

ROOT = Path(os.environ["FREEFALL_ROOT"])


def sandbox(tmp_path: Path, requirements: str, constraints: str) -> Path:
    """A copy of the setup scripts in a scratch checkout with its own requirements and pins."""
    root = tmp_path / "checkout"
    shutil.copytree(ROOT / "setup", root / "setup", ignore=shutil.ignore_patterns("constraints.txt"))
    shutil.copytree(ROOT / "scripts", root / "scripts", ignore=shutil.ignore_patterns("__pycache__"))
    (root / "setup" / "requirements.txt").write_text(requirements)
    (root / "setup" / "constraints.txt").write_text(constraints)
    return root


def run(root: Path, *argv: str, **env: str) -> subprocess.CompletedProcess[str]:
    clean = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "PYTHONPATH", "AMENT_PREFIX_PATH")}
    return subprocess.run(
        [str(root / argv[0]), *argv[1:]], capture_output=True, text=True, timeout=240, env={**clean, **env}
    )


def test_broken_pin_names_the_step_and_blocks_the_cli(tmp_path):
    root = sandbox(tmp_path, "numpy\n", "numpy==0.0.0.999\n")
    result = run(root, "setup/setup.sh")
    assert result.returncode != 0
    assert "step 3/8 'install Python packages' FAILED" in result.stderr
    assert "numpy" in result.stderr  # pip's own words about the pin are shown
    assert "what to do:" in result.stderr
    assert not (root / ".venv" / ".freefall-ready").exists()
    # The CLI refuses to run on the half-set-up checkout, with the same report.
    cli = run(root, "scripts/freefall", "doctor")
    assert cli.returncode != 0
    assert "'install Python packages' FAILED" in cli.stderr
    assert "python" not in cli.stdout  # doctor never ran


def test_unusable_python_names_the_first_step(tmp_path):
    root = sandbox(tmp_path, "numpy\n", "numpy==2.0.0\n")
    result = run(root, "setup/setup.sh", FREEFALL_PYTHON=str(tmp_path / "no-such-python"))
    assert result.returncode != 0
    assert "step 1/8 'find Python' FAILED" in result.stderr
    assert "FREEFALL_PYTHON" in result.stderr
    assert not (root / ".venv").exists()


def test_missing_build_tools_are_named_with_their_apt_packages(tmp_path):
    root = sandbox(tmp_path, "numpy\n", "numpy==2.0.0\n")
    bin_dir = tmp_path / "bin"  # the system's commands without cmake and the C++ compilers
    bin_dir.mkdir()
    hidden = {"cmake", "c++", "g++", "clang++"}
    for directory in ("/usr/local/bin", "/usr/bin", "/bin"):
        for tool in Path(directory).iterdir():
            if tool.name not in hidden and not (bin_dir / tool.name).exists():
                (bin_dir / tool.name).symlink_to(tool)
    result = run(root, "setup/setup.sh", PATH=str(bin_dir), FREEFALL_PYTHON=shutil.which("python3"))
    assert result.returncode != 0
    assert "step 1/8 'check prerequisites' FAILED" in result.stderr
    assert "cmake (apt install cmake)" in result.stderr
    assert "a C++ compiler (apt install g++)" in result.stderr
    assert "venv" not in result.stderr.split("what to do:")[1]  # what is there is not named
    assert not (root / ".venv").exists()


def test_freefall_python_naming_another_interpreter_makes_the_venv_anew_and_unset_keeps_it(tmp_path):
    root = sandbox(tmp_path, "numpy\n", "numpy==2.0.0\n")
    pythons = []
    for name in ("python_a", "python_b"):  # two names of an interpreter, as two interpreters would be
        wrapper = tmp_path / name
        wrapper.write_text(f'#!/bin/sh\nexec "{shutil.which("python3")}" "$@"\n')
        wrapper.chmod(0o755)
        pythons.append(str(wrapper))
    venv = root / ".venv"

    def setup(python: str | None) -> None:  # stops at the pins (missing), past the venv
        env = {"FREEFALL_CONSTRAINTS": str(tmp_path / "no-pins.txt")}
        result = run(root, "setup/setup.sh", **env, **({"FREEFALL_PYTHON": python} if python else {}))
        assert "step 3/8 'install Python packages' FAILED" in result.stderr, result.stderr

    setup(pythons[0])
    assert (venv / ".freefall-python").read_text().strip() == pythons[0]
    (venv / "mark").touch()
    setup(pythons[0])  # the same interpreter: the venv stays
    assert (venv / "mark").exists()
    setup(pythons[1])  # another: made anew from it
    assert not (venv / "mark").exists()
    assert (venv / ".freefall-python").read_text().strip() == pythons[1]
    (venv / "mark").touch()
    setup(None)  # none asked for: the venv stays what it is
    assert (venv / "mark").exists()
