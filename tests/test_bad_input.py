"""Bad input at every entry point: one line naming the file/line, key or field, the value and what is allowed;
exit 2; no traceback. Grouped by family: cross-checks, types, integers, encodings, duplicate keys, ranges,
paths, unknown names."""

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from freefall_common import names
from freefall_rig.client import RigClient
from freefall_rig.launching import node_executable

ROOT = Path(os.environ["FREEFALL_ROOT"])
SIM = node_executable(*names.EXECUTABLES["sim"])
MONITOR = node_executable(*names.EXECUTABLES["monitor"])


def freefall(*argv: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "freefall_cli", *argv], capture_output=True, text=True, timeout=120, cwd=ROOT
    )


def refused(result: subprocess.CompletedProcess[str], *words: str) -> None:
    """Exit 2, one line on stderr with every word, no traceback."""
    text = result.stdout + result.stderr
    assert result.returncode == 2, text
    assert "Traceback" not in text, text
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, result.stderr
    for word in words:
        assert word in lines[0], (word, lines[0])


# ----- freefall simulate / sweep / optimize ------------------------------------------------------------
@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--set", "nose_gear.actuator_rod_diameter=0.09"], ["actuator_rod_diameter", "actuator_bore"]),  # cross
        (["--set", "nose_gear.drag_wheel_count=1.99"], ["drag_wheel_count", "1.99", "whole number"]),  # integer
        (["--set", "fluid.temperature=hot"], ["fluid.temperature", "'hot'", "[-40, 70]"]),  # type
        (["--set", "fluid.temperature=500"], ["fluid.temperature", "500", "[-40, 70]"]),  # range
        (["--airspeed", "nan"], ["true_airspeed", "nan", "[0, 200]"]),  # range (NaN)
        (["--set", "fluid.temperatur=3"], ["fluid.temperatur", "did you mean"]),  # unknown name
        (["--csv", "/proc/forbidden/run.csv"], ["--csv", "/proc/forbidden"]),  # path
        (["--plot", "/proc/forbidden"], ["--plot", "/proc/forbidden"]),  # path
    ],
    ids=["cross-check", "integer", "type", "range", "nan", "unknown", "csv path", "plot path"],
)
@pytest.mark.unit
def test_simulate_refuses(argv, words):
    refused(freefall("simulate", *argv), *words)


@pytest.mark.unit
@pytest.mark.parametrize(
    ("content", "words"),
    [
        (b"fluid:\n  temperature: 10\nfluid:\n  temperature: 20\n", ["line 3", "'fluid'", "twice"]),  # duplicates
        (b"fluid:\n  temperature: 10 # \xff\xfe\n", ["line 2", "not UTF-8"]),  # encoding
        (b"fluid: [1, 2\n", ["not valid YAML"]),
        (b"nose_gear:\n  drag_wheel_count: 2.5\n", ["drag_wheel_count", "whole number"]),
    ],
    ids=["duplicate key", "encoding", "yaml", "integer"],
)
def test_a_bad_parameter_file_is_refused_naming_the_file(tmp_path, content, words):
    path = tmp_path / "params.yaml"
    path.write_bytes(content)
    refused(freefall("simulate", "--params", str(path)), str(path), *words)


@pytest.mark.unit
@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["model", "--repeat", "0"], ["--repeat 0", ">= 1"]),
        (["model", "--min-seconds", "-1"], ["--min-seconds -1", "[0, 600]"]),
        (["soak", "--minutes", "0"], ["--minutes 0", "[0.05, 1440]"]),
        (["sweep", "--cases", "5"], ["--cases 5", "10..1000000"]),
        (["node", "--load", "99"], ["--load 99", "0..64"]),
    ],
    ids=["repeat", "min-seconds", "minutes", "cases", "load"],
)
def test_bench_refuses_options_out_of_range(argv, words):
    refused(freefall("bench", *argv), *words)


@pytest.mark.unit
def test_sweep_and_optimize_refuse_inconsistent_parameters(tmp_path):
    refused(
        freefall("sweep", "--grid", "airspeed=0:100:2", "--set", "nose_gear.actuator_rod_diameter=0.09"),
        "actuator_rod_diameter",
    )
    study = tmp_path / "study.yaml"
    study.write_text(
        "variables:\n  nose_gear.restrictor_extend_diameter: [0.5e-3, 4e-3]\nminimize: max(extension_time)\n"
        "minimize: max(kinetic_energy_at_lock)\n"
    )
    refused(freefall("optimize", "--study", str(study)), "line 4", "'minimize'", "twice")


@pytest.mark.unit
@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["sweep", "--grid", "airspeed=60:100:2", "--workers", "-3"], ["--workers -3", "0 (every core) to 256"]),
        (["sweep", "--lhs", "5", "--range", "airspeed=60:100", "--seed", "-1"], ["--seed -1", ">= 0"]),
        (["sweep", "--lhs", "5", "--range", "airspeed=60:100", "--range", "airspeed=70:80"], ["airspeed", "twice"]),
        (["sweep", "--grid", "roll-deg=0:5:2", "--grid", "roll=0:10:3"], ["roll", "twice"]),
        (["sweep", "--grid", "airspeed=60:100:2.5"], ["airspeed", "POINTS 2.5", "whole number"]),
        (["sweep", "--grid", "airspeed=60:100:2", "--scheduler", "nowhere"], ["--scheduler nowhere", "connect"]),
        (["sweep", "--grid", "airspeed=60:100:2", "--scheduler", "tcp://127.0.0.1:1"], ["127.0.0.1:1", "connect"]),
        (["optimize", "--max-iterations", "0"], ["--max-iterations 0", "1..10000"]),
        (["simulate", "--params", "/"], ["--params /", "a directory"]),
        (["rig", "--namespace", "/1abc"], ["--namespace '/1abc'", "starts with a number"]),
        (["rig", "--namespace", "/rig a"], ["--namespace '/rig a'", "alphanumerics"]),
    ],
    ids=[
        "sweep workers", "sweep seed", "axis twice", "axis twice in degrees", "grid points", "scheduler address",
        "scheduler unreachable", "optimize iterations", "params directory", "namespace digit", "namespace space",
    ],
)  # fmt: skip
def test_study_and_rig_options_out_of_their_range_are_refused(argv, words, monkeypatch):
    monkeypatch.setenv("DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT", "2s")  # an unreachable scheduler: Dask's 30 s
    refused(freefall(*argv), *words)


@pytest.mark.unit
@pytest.mark.parametrize(
    ("argv", "words"),
    [
        # a million cases: refused after them, the call would time out
        (["sweep", "--lhs", "1000000", "--range", "airspeed=60:100", "--csv", "/proc/forbidden/cases.csv"], []),
        (["sweep", "--grid", "airspeed=60:100:1000", "--grid", "roll=0:10:1000", "--plot", "/proc/forbidden"], []),
        (["optimize", "--plot", "/proc/forbidden"], []),  # the paper's study: dozens of model runs
        (["replay", "{empty}", "--plot", "/proc/forbidden"], []),  # refused after reading: "not a recording"
        (["sweep", "--lhs", "1000000", "--range", "airspeed=60:100", "--csv", "{empty}"], ["is a directory"]),
    ],
    ids=["sweep csv", "sweep plots", "optimize plot", "replay plots", "sweep csv is a directory"],
)
def test_where_results_go_is_refused_before_the_work_that_makes_them(tmp_path, argv, words):
    empty = tmp_path / "empty"
    empty.mkdir()
    argv = [str(empty) if a == "{empty}" else a for a in argv]
    flag, path = next((a, b) for a, b in zip(argv, argv[1:]) if a in ("--csv", "--plot"))
    refused(freefall(*argv), flag, path, *words or ["cannot create"])


# ----- scenarios (freefall rig) -------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("timeline:\n  - {at: 1, release: [nose_gear, nose_gear]}\n", ["line 2", "'release'", "twice"]),
        ("timeline:\n  - {at: 1, release: all}\n  - {at: 5, release: [nose_gear]}\n", ["line 3", "again"]),
        ("timeline:\n  - {at: 1, release: all}\nexpect:\n  reports: 2.5\n", ["line 4", "'reports'", "whole"]),
        (
            "timeline:\n  - {at: 1, release: all}\nlimits:\n  nose_gear: {lock_energy_min: 50, lock_energy_max: 10}\n",
            ["line 4", "'nose_gear'", "empty"],
        ),
        (
            "timeline:\n  - {at: 1, release: all}\nparameters:\n  nose_gear.actuator_rod_diameter: 0.09\n",
            ["actuator_rod_diameter", "actuator_bore"],
        ),
        ("timeline:\n  - {at: 1, release: all}\ntimeline:\n  - {at: 2, release: all}\n", ["line 3", "twice"]),
    ],
    ids=["release twice", "released again", "reports", "limits", "cross-check", "duplicate key"],
)
@pytest.mark.unit
def test_rig_refuses_a_bad_scenario_before_starting_anything(tmp_path, text, words):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    began = time.monotonic()
    refused(freefall("rig", "--scenario", str(path)), str(path), *words)
    assert time.monotonic() - began < 20


@pytest.mark.unit
def test_a_non_utf8_scenario_is_refused(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_bytes(b"timeline:\n  - {at: 1, release: all}  # \xff\n")
    refused(freefall("rig", "--scenario", str(path)), "line 2", "not UTF-8")


# ----- bags ---------------------------------------------------------------------------------------------
@pytest.mark.unit
@pytest.mark.parametrize("command", [["bag", "info"], ["replay"], ["bag", "recover"]])
def test_bag_commands_refuse_what_is_not_a_recording(tmp_path, command):
    empty = tmp_path / "empty"
    empty.mkdir()
    refused(freefall(*command, str(empty)), str(empty))
    file = tmp_path / "file.mcap"
    file.write_bytes(b"\x89MCAP0\r\ngarbage")
    refused(freefall(*command, str(file)), str(file), "file")
    killed = tmp_path / "killed"
    killed.mkdir()
    (killed / "killed_0.mcap").write_bytes(b"not an mcap at all")
    if command != ["bag", "recover"]:
        refused(freefall(*command, str(killed)), "freefall bag recover")


# ----- node start parameters ----------------------------------------------------------------------------
def start_refused(node_process, argv: list[str], *words: str) -> None:
    proc = node_process(argv, name="node")
    deadline = time.monotonic() + 30
    while proc.is_running() and time.monotonic() < deadline:
        time.sleep(0.05)
    log = proc.log_text()
    assert proc.returncode == 2, log
    assert "Traceback" not in log, log
    line = next(line for line in log.splitlines() if "refusing to start" in line)
    for word in words:
        assert word in line, (word, line)


@pytest.mark.parametrize(
    ("params", "words"),
    [
        (["publish_rate:=0.0"], ["publish_rate", "[1, 1000]"]),
        (["publish_rate:=nan"], ["publish_rate", "[1, 1000]"]),
        (["publish_rate:=fast"], ["publish_rate", "'fast'"]),
        (["real_time_factor:=-1.0"], ["real_time_factor", "[0.01, 100]"]),
        (["fluid.temperature:=500.0"], ["fluid.temperature", "500", "[-40, 70]"]),
        (["nose_gear.drag_wheel_count:=1.99"], ["drag_wheel_count", "whole number"]),
        (["nose_gear.actuator_rod_diameter:=0.09"], ["actuator_rod_diameter", "actuator_bore"]),
        (["publsh_rate:=10.0"], ["publsh_rate", "did you mean publish_rate"]),
        (["wait_for_monitor:=maybe"], ["wait_for_monitor", "true, false"]),
    ],
    ids=["zero", "nan", "type", "factor", "temperature", "integer", "cross-check", "unknown", "flag"],
)
def test_the_sim_refuses_to_start_with_a_bad_parameter_naming_it(node_process, params, words):
    start_refused(node_process, [SIM, "--ros-args", *[a for p in params for a in ("-p", p)]], *words)


@pytest.mark.parametrize(
    ("params", "words"),
    [
        (["bag_dir:=/proc/forbidden"], ["bag_dir", "/proc/forbidden"]),
        (["bag_path:=/etc"], ["bag_path", "/etc", "not an empty directory"]),
        (["stale_timeout:=nan"], ["stale_timeout", "[0.05, 60]"]),
        (["lock_energy_min:=[1.0, 2.0]"], ["lock_energy_min", "3 numbers"]),
        (["lock_energy_min:=[50.0, 2.0, 2.0]", "lock_energy_max:=[10.0, 60.0, 60.0]"], ["lock_energy_min", "empty"]),
        (["storage:=zip"], ["storage", "mcap, sqlite3"]),
        (["recrd:=false"], ["recrd", "did you mean record"]),
    ],
    ids=["bag_dir", "bag_path", "nan", "length", "band", "storage", "unknown"],
)
def test_the_monitor_refuses_to_start_with_a_bad_parameter_naming_it(node_process, params, words):
    start_refused(node_process, [MONITOR, "--ros-args", *[a for p in params for a in ("-p", p)]], *words)


@pytest.mark.parametrize(
    ("node", "value"),
    [("sim", "abc"), ("monitor", "233"), ("console", "-1")],  # not a number, above 232, below 0
)
def test_a_node_refuses_to_start_on_a_ros_domain_id_that_names_no_domain(tmp_path, node, value):
    """rcl refused "abc" with a traceback, Fast DDS "233" with error lines and exit 1; "-1" ran on a domain."""
    argv = {"sim": [SIM], "monitor": [MONITOR], "console": [node_executable(*names.CONSOLE_EXECUTABLE)]}[node]
    result = subprocess.run(
        argv, env={**os.environ, "ROS_DOMAIN_ID": value}, capture_output=True, text=True, timeout=60, cwd=tmp_path
    )
    text = result.stdout + result.stderr
    assert result.returncode == 2, text
    assert "Traceback" not in text, text
    line = next(line for line in text.splitlines() if "refusing to start" in line)
    assert f"ROS_DOMAIN_ID={value!r}" in line and "0..232" in line, line


@pytest.mark.unit
def test_bag_play_refuses_a_ros_domain_id_that_names_no_domain(tmp_path, monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", "rig_a")
    refused(freefall("bag", "play", str(tmp_path)), "ROS_DOMAIN_ID='rig_a'", "0..232")


def test_the_sim_refuses_bad_run_time_parameter_changes_counts_them_and_keeps_going(node_process, ros_domain):
    node_process([SIM, "--ros-args", "-p", "mode:=fast"], name="sim")
    client = RigClient(ros_domain)
    try:
        client.wait_for_sim(20)
        cases = [
            ({"fluid.temperature": "30"}, "not a number"),  # a string is refused, not converted
            ({"fluid.temperature": 500.0}, "fluid.temperature"),  # rclpy's own range refusal, counted too
            ({"publsh_rate": 10.0}, "publsh_rate"),  # undeclared: named
            ({"mode": "realtime"}, "mode"),  # read-only
        ]
        for values, words in cases:
            result = client.set_parameters(names.SIM_NODE, **values)[0]
            assert not result.successful and words in result.reason, (values, result.reason)
        client.wait_for(lambda: client.diagnostic_value("rejected") == len(cases), 10, "every refusal counted")
        from rcl_interfaces.srv import GetParameters

        answer = client.call(
            GetParameters, f"/{names.SIM_NODE}/get_parameters", GetParameters.Request(names=["fluid.temperature"])
        )
        assert answer.values[0].type == 3 and answer.values[0].double_value == 20.0  # still a number, unchanged
        assert client.latest() is not None
    finally:
        client.close()
