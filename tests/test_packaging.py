"""Packaging for a ROS Jazzy install from apt: the packages rosdep and colcon find in a clone, their declared
dependencies against what their code imports (both ways), and the launch file against what the nodes have."""

import ast
import importlib.util
import os
import struct
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_prefix
from catkin_pkg.packages import find_packages

from freefall_common import names

ROOT = Path(os.environ["FREEFALL_ROOT"])
PACKAGES = find_packages(str(ROOT))  # what `rosdep install --from-paths` and colcon see in a clone
# Imports that are not ROS packages, and their rosdep keys (checked against rosdistro's rosdep/python.yaml).
SYSTEM_KEYS = {
    "yaml": "python3-yaml",
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "numba": "python3-numba",
    "psutil": "python3-psutil",
    "pytest": "python3-pytest",
    "rosbags": "python3-rosbags-pip",
    "mcap": "mcap-ros2-support",  # the key's pip package brings the mcap library
    "catkin_pkg": "python3-catkin-pkg-modules",
    "tornado": "python3-tornado",
    "selenium": "python3-selenium",
}
# Imports without a rosdep key: the package.xml must say so in a comment naming them.
KEYLESS = ("dask", "distributed")
# ROS packages this machine's pip-installed ROS lacks (so they are not in its ament index).
ROS_ONLY_IN_APT = ("launch", "launch_ros")
BUILD_ONLY = ("setuptools",)  # setup.py's: ament_python brings it
# The ROS packages installed here (the ament index of the rig's venv).
ROS_PACKAGES = {p.name for p in (Path(sys.prefix) / "share" / "ament_index" / "resource_index" / "packages").iterdir()}
LAUNCH_FILE = ROOT / "freefall_rig" / "launch" / "rig.launch.py"


def test_a_clone_holds_each_package_once():
    assert sorted(pkg.name for pkg in PACKAGES.values()) == sorted(
        path.parent.name for path in ROOT.glob("*/package.xml")
    )
    assert all(Path(path).parent == Path(".") for path in PACKAGES), f"packages found inside others: {list(PACKAGES)}"


def imported_modules(files: list[Path]) -> set[str]:
    """Top-level names of the absolute imports in ``files`` (anywhere in them, functions included)."""
    found = set()
    for path in files:
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                found.update(alias.name.split(".")[0] for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                found.add(node.module.split(".")[0])
    return found


def keys_of(modules: set[str], package: str) -> set[str]:
    """The rosdep keys ``modules`` need (stdlib, the package itself and keyless imports need none)."""
    ros_packages = ROS_PACKAGES | {pkg.name for pkg in PACKAGES.values()} | set(ROS_ONLY_IN_APT)
    keys = set()
    for module in modules - set(sys.stdlib_module_names) - {package} - set(BUILD_ONLY) - set(KEYLESS):
        if module in ros_packages:
            keys.add(module)
        else:
            assert module in SYSTEM_KEYS, f"{package} imports {module}: add its rosdep key to package.xml and here"
            keys.add(SYSTEM_KEYS[module])
    return keys


PYTHON_PACKAGES = sorted(pkg.name for pkg in PACKAGES.values() if (ROOT / pkg.name / "setup.py").exists())


@pytest.mark.parametrize("package", PYTHON_PACKAGES)
def test_package_xml_declares_exactly_what_the_code_imports(package):
    pkg = next(p for p in PACKAGES.values() if p.name == package)
    source = [
        p
        for p in (ROOT / package).rglob("*.py")
        if p.name != "setup.py" and "test" not in p.relative_to(ROOT / package).parts
    ]
    tests = list((ROOT / package / "test").glob("*.py"))
    run = {d.name for d in pkg.exec_depends}  # <depend> counts as an exec_depend too
    needed = keys_of(imported_modules(source), package)
    assert needed - run == set(), f"{package}: imported but not an exec_depend"
    assert run - needed == set(), f"{package}: declared but not imported"
    test_needed = keys_of(imported_modules(tests), package) - run
    assert test_needed <= {d.name for d in pkg.test_depends}, f"{package}: tests import undeclared {test_needed}"
    comments = " ".join(
        c.text
        for c in ET.parse(
            ROOT / package / "package.xml", ET.XMLParser(target=ET.TreeBuilder(insert_comments=True))
        ).iter(ET.Comment)
    )
    for module in KEYLESS:
        if module in imported_modules(source):
            assert module in comments, f"{package}: imports {module}, which has no rosdep key; say so in package.xml"


@pytest.mark.parametrize("package", PYTHON_PACKAGES)
def test_the_installed_modules_carry_their_bytecode(package):
    """setup installs each module with a current .pyc, even where PYTHONDONTWRITEBYTECODE is set (on this
    machine, and on many CI images): setuptools then skips its compile, and every node, command and test process
    compiled the rig's modules from source at each import. Current: the header names this interpreter and the
    source's modification time and size, as the import system checks them."""
    modules = list((Path(get_package_prefix(package)) / "lib").rglob(f"{package}/**/*.py"))
    assert modules, f"{package}: no installed module"
    stale = []
    for source in modules:
        try:
            header = Path(importlib.util.cache_from_source(str(source))).read_bytes()[:16]
        except FileNotFoundError:
            header = b""
        stat = source.stat()
        expected = importlib.util.MAGIC_NUMBER + bytes(4) + struct.pack("<II", int(stat.st_mtime), stat.st_size)
        if header != expected:
            stale.append(source.name)
    assert not stale, f"{package}: no current bytecode for {sorted(stale)}"


def test_the_interfaces_depend_on_every_package_their_messages_use():
    pkg = next(p for p in PACKAGES.values() if p.name == "freefall_interfaces")
    used = set()
    for path in [*(ROOT / "freefall_interfaces").glob("msg/*.msg"), *(ROOT / "freefall_interfaces").glob("srv/*.srv")]:
        for line in path.read_text().splitlines():
            kind = line.split("#")[0].split()
            if kind and "/" in kind[0]:
                used.add(kind[0].split("/")[0])
    assert {d.name for d in pkg.build_depends} == used
    assert used <= {d.name for d in pkg.exec_depends}


# ----- the launch file ------------------------------------------------------------------------------
def launch_calls(kind: str) -> list[ast.Call]:
    tree = ast.parse(LAUNCH_FILE.read_text())
    return [n for n in ast.walk(tree) if isinstance(n, ast.Call) and getattr(n.func, "id", None) == kind]


def keyword(call: ast.Call, name: str) -> ast.expr:
    return next(k.value for k in call.keywords if k.arg == name)


def test_the_launch_file_declares_the_documented_arguments():
    arguments = {ast.literal_eval(call.args[0]): call for call in launch_calls("DeclareLaunchArgument")}
    assert set(arguments) == {"mode", "namespace", "use_sim_time", "bag_dir"}
    assert tuple(ast.literal_eval(keyword(arguments["mode"], "choices"))) == names.MODES
    used = {ast.literal_eval(call.args[0]) for call in launch_calls("LaunchConfiguration")}
    assert used == set(arguments), "an argument is declared but not used, or used but not declared"


def test_the_launch_file_starts_existing_executables_with_parameters_they_have(in_process, tmp_path):
    from rclpy.parameter import Parameter

    from freefall_monitor.monitor_node import MonitorNode
    from freefall_sim.sim_node import SimNode

    handle = in_process(
        lambda context: [
            SimNode(context=context),
            MonitorNode(context=context, parameter_overrides=[Parameter("bag_dir", value=str(tmp_path))]),
        ]
    )
    declared = {node.get_name(): set(node._parameters) for node in handle.nodes}
    started = set()
    for call in launch_calls("Node"):
        package, executable, name = (ast.literal_eval(keyword(call, k)) for k in ("package", "executable", "name"))
        assert (package, executable) in names.EXECUTABLES.values()
        assert (Path(get_package_prefix(package)) / "lib" / package / executable).is_file()
        parameters = {ast.literal_eval(key) for mapping in keyword(call, "parameters").elts for key in mapping.keys}
        assert set(parameters) <= declared[name], f"{name} has no parameter {set(parameters) - declared[name]}"
        started.add(name)
    assert started == {names.SIM_NODE, names.MONITOR_NODE}
