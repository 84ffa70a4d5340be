"""The scenario library through the launch-free rig, the runner's robustness, and scenario validation."""

import json
import os
import signal
import subprocess
import sys
import time
from argparse import Namespace
from pathlib import Path
from types import SimpleNamespace

import psutil
import pytest
from doctables import documented

from freefall_common.gears import GEAR_IDS
from freefall_common.outcomes import Outcome
from freefall_monitor.monitor import Monitor
from freefall_rig.rig import Rig
from freefall_rig.runner import ScenarioResult, judge_expectations, run_scenario, settle_time
from freefall_rig.scenario import ScenarioError, load_scenario, parse_scenario

ROOT = Path(os.environ["FREEFALL_ROOT"])
LIBRARY = sorted((ROOT / "scenarios").glob("*.yaml"))
JUDGED_AT_LENGTH = "uplock_jam_cleared_by_reset"  # run (and its expectations checked) by its own test below
REQUIRED = {
    "nominal",
    "roll-left",
    "roll-right",
    "high-airspeed",
    "low-airspeed",
    "high-altitude",
    "cold-fluid",
    "load-factor-1.5g",
    "load-factor-0.5g",
    "partial-release",
    "uplock-jam",
    "downlock-sensor-failure",
    "clogged-restrictor",
    "reset-and-second-extension",
    "uplock-jam-cleared-by-reset",
    "partial-release-then-the-rest",
}


def test_the_library_holds_every_required_scenario():
    assert {load_scenario(p).name for p in LIBRARY} >= REQUIRED


@pytest.mark.parametrize("path", [p for p in LIBRARY if p.stem != JUDGED_AT_LENGTH], ids=lambda p: p.stem)
def test_library_scenario_meets_its_expectations_in_fast_mode(path, tmp_path):
    # The nodes in this process (a rig option of its own): what a scenario expects is the model's and the
    # monitor's to meet, and a node process started per scenario cost twice the CPU of its run (imports, the
    # compiled model, DDS discovery). The scenarios through node processes are the tests below.
    result = run_scenario(load_scenario(path), mode="fast", bag=tmp_path / "bag", in_process=True)
    assert result.ok, "\n".join(result.failures)


def test_nominal_scenario_in_realtime_mode(tmp_path):
    result = run_scenario(load_scenario(ROOT / "scenarios" / "nominal.yaml"), mode="realtime", bag=tmp_path / "bag")
    assert result.ok, "\n".join(result.failures)


@pytest.mark.unit
def test_the_indication_window_counts_from_the_report_however_far_the_runner_trails():
    # A gear locked at 10.74 s with a failed downlock sensor: GEAR DISAGREE is due disagree_time later. In fast
    # mode the runner's newest state trailed that report by 1.24 s in a failed CI run, and its window ended first.
    lock, due = 10.74, 10.74 + Monitor().disagree_time
    windows = {settle_time([lock], lock - trail, expected=1) for trail in (1.24, 0.3, 0.0, -0.5)}
    assert len(windows) == 1  # the same sim time, whatever the runner had seen
    assert windows.pop() > due
    # no report, or fewer than expected: from the latest state seen (the runner gave up waiting there)
    assert settle_time([], 30.0, expected=1) > 30.0
    assert settle_time([lock], 30.0, expected=2) > 30.0


def test_indication_messages_until_a_time_leave_out_later_indications(tmp_path):
    def shown(at: float, *messages: str) -> object:
        return SimpleNamespace(header=SimpleNamespace(stamp=SimpleNamespace(sec=int(at), nanosec=0)), messages=messages)

    rig = Rig("fast", bag_dir=tmp_path / "bag")  # not started: only its client's indications are read
    rig.client = SimpleNamespace(indications=[shown(1), shown(2, "GEAR DISAGREE"), shown(3, "GEAR DISAGREE", "X")])
    assert rig.indication_messages() == ["GEAR DISAGREE", "X"]
    assert rig.indication_messages(until=2.0) == ["GEAR DISAGREE"]
    assert rig.indication_messages(until=1.5) == []


def test_scenario_report_equals_replay_of_its_bag(tmp_path):
    bag = tmp_path / "bag"
    result = run_scenario(load_scenario(ROOT / "scenarios" / "roll_left.yaml"), bag=bag)
    replayed = subprocess.run(
        [sys.executable, "-m", "freefall_cli", "replay", str(bag), "--json"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    document = json.loads(replayed.stdout)
    assert document["report"]["summary"] == result.reports[-1].summary
    for gear_id, gear in result.gears().items():
        for key in (
            "extension_time",
            "locked",
            "kinetic_energy_at_lock",
            "peak_angular_velocity",
            "peak_pressure",
            "time_ok",
            "energy_ok",
            "detail",
        ):
            assert document["gears"][gear_id][key] == gear[key], (gear_id, key)


def test_every_extension_is_judged_not_only_the_last(tmp_path, capsys):
    # A jammed nose uplock fails the first extension; a reset clears it and the second passes. Judged on the
    # last report alone, the run (and its replay) said PASS.
    path = ROOT / "scenarios" / f"{JUDGED_AT_LENGTH}.yaml"
    bag = tmp_path / "bag"
    result = run_scenario(load_scenario(path), mode="fast", bag=bag, in_process=True)
    assert result.ok, "\n".join(result.failures)
    assert [r.passed for r in result.reports] == [False, True]
    document = result.document()
    assert [e["report"]["passed"] for e in document["extension_reports"]] == [False, True]
    assert not document["extension_reports"][0]["gears"]["nose_gear"]["locked"]
    assert document["extension_reports"][1]["gears"]["nose_gear"]["locked"]
    assert document["report"] == document["extension_reports"][1]["report"]

    every_passes = parse_scenario({"timeline": [{"at": 1, "release": "all"}], "expect": {"reports": 2}}, "t", "t")
    failures = judge_expectations(every_passes, result, expected_reports=2)
    assert len(failures) == 1 and failures[0].startswith("extension 1 of 2: expected the monitor to say PASS")
    assert "GEAR NOT DOWN" in result.indication_messages

    from freefall_cli.replay import run_replay  # in this process: the replay's imports are loaded already

    plots = tmp_path / "plots"
    capsys.readouterr()
    assert run_replay(Namespace(bag=str(bag), json=True, plot=str(plots))) == 1
    replay = json.loads(capsys.readouterr().out)
    assert set(replay) == {key for (key,) in documented("freefall replay --json", 1)}  # every key, as documented
    assert replay["passed"] is False
    # each extension drawn on its own, the failed first one too
    assert {str(plots / f"extension_{k}" / "summary.png") for k in (1, 2)} <= set(replay["plots"])
    assert [e["passed"] for e in replay["extension_reports"]] == [False, True]
    assert [e["summary"] for e in replay["extension_reports"]] == [r.summary for r in result.reports]
    assert replay["extension_reports"][0]["failed_gear_ids"] == ["nose_gear"]
    assert run_replay(Namespace(bag=str(bag), json=False, plot=None)) == 1
    text = capsys.readouterr().out
    assert "extension 1 of 2: " + result.reports[0].summary in text
    assert "extension 2 of 2: " + result.reports[1].summary in text


def test_a_reset_mid_extension_in_fast_mode_interrupts_it_at_its_time(tmp_path):
    # A fast sim runs up to fast_max_lead (10 s) ahead of the monitor: a reset asked for once the monitor had
    # seen 3 s came after the whole extension, which then passed, where the scenario interrupts it.
    timeline = [{"at": 0.5, "release": "all"}, {"at": 3.0, "reset": True}, {"at": 4.0, "release": "all"}]
    expect = {"extensions": [{"passed": False}, {"passed": True}]}
    scenario = parse_scenario({"timeline": timeline, "expect": expect}, "t", "t")
    result = run_scenario(scenario, mode="fast", bag=tmp_path / "bag", in_process=True)
    assert result.ok, "\n".join(result.failures)  # (a reset more than two ticks late counts as a late command)
    assert [Outcome(r.outcome) for r in result.reports] == [Outcome.INTERRUPTED, Outcome.JUDGED]
    assert "reset" in result.reports[0].summary and set(result.reports[0].failed_gear_ids) == set(GEAR_IDS)
    from freefall_cli.replay import plot_recording, replay_document

    _, replayed = replay_document(tmp_path / "bag")  # the interrupted one too, though no gear finished in it
    plots = plot_recording(replayed, tmp_path / "plots")
    assert {p.parent.name for p in plots} == {"extension_1", "extension_2"}


def test_a_reset_in_realtime_mode_comes_at_its_time(tmp_path):
    # The runner asked for a realtime reset once the monitor had judged its time, which the monitor's
    # indications (10 Hz of wall time) told it up to 0.1 s later: the reset came 65-105 ms (6-10 ticks) late. It
    # is now a reset command stamped for its time.
    from freefall_common import names
    from freefall_monitor.reading import read_messages
    from freefall_rig.client import stamp_seconds
    from freefall_rig.runner import TICK

    timeline = [{"at": 0.5, "release": "all"}, {"at": 1.5, "reset": True}]
    scenario = parse_scenario({"timeline": timeline, "expect": {"passed": False}}, "t", "t")
    result = run_scenario(scenario, mode="realtime", bag=tmp_path / "bag")
    assert result.ok, "\n".join(result.failures)  # (a reset more than two ticks late counts as a late command)
    [report] = result.reports
    assert Outcome(report.outcome) is Outcome.INTERRUPTED
    [reset_at] = result.reset_stamps
    assert stamp_seconds(report.header.stamp) == pytest.approx(reset_at, abs=1e-6)  # the monitor saw it there
    [(_, _, release)] = read_messages(result.bag, {names.CMD_RELEASE})
    late = reset_at - stamp_seconds(release.header.stamp) - 1.0
    assert 0.0 <= late <= 2 * TICK, f"the reset's tick {late * 1000:.1f} ms after its time"  # the first tick at/after


def test_a_reset_made_late_fails_the_run_whatever_the_sim_counted(tmp_path, monkeypatch):
    # The runner counted a reset more than two ticks late, then replaced its count with the sim's own (which
    # counts the stamped commands only): the run passed.
    real_reset = Rig.reset

    def late_reset(rig: Rig, at: float | None = None) -> float:
        due = rig.sim_time  # held there for it
        rig.resume()
        rig.client.wait_for(lambda: rig.sim_time >= due + 0.1, 10.0, "the sim ten ticks past the reset's time")
        rig.hold()
        return real_reset(rig, at)

    monkeypatch.setattr(Rig, "reset", late_reset)
    timeline = [{"at": 0.5, "release": "all"}, {"at": 1.5, "reset": True}]
    scenario = parse_scenario({"timeline": timeline, "expect": {"passed": False}}, "t", "t")
    result = run_scenario(scenario, mode="fast", bag=tmp_path / "bag", in_process=True)
    assert result.late_commands == 1
    assert any("took effect late" in failure for failure in result.failures), result.failures


def synthetic_report(at: float, *gear_ids: str) -> SimpleNamespace:
    """An ExtensionReport that passed every one of ``gear_ids``, stamped ``at`` (s)."""
    stamp = SimpleNamespace(sec=int(at), nanosec=0)
    events = [
        SimpleNamespace(
            gear_id=g,
            lock_time=stamp,
            extension_time=6.9,
            kinetic_energy_at_lock=30.0,
            peak_angular_velocity=0.4,
            peak_pressure=2e6,
            time_ok=True,
            energy_ok=True,
            detail="locked",
        )
        for g in gear_ids
    ]
    return SimpleNamespace(
        header=SimpleNamespace(stamp=stamp), events=events, failed_gear_ids=[], passed=True, summary="PASS", outcome=0
    )


@pytest.mark.unit
def test_a_released_gear_no_report_judged_fails_the_run_and_so_does_one_judged_twice():
    timeline = [{"at": 0.5, "release": ["nose_gear"]}, {"at": 10, "release": ["left_main_gear", "right_main_gear"]}]
    scenario = parse_scenario({"timeline": timeline}, "t", "t")
    result = ScenarioResult(scenario, "fast", Path("bag"), reports=[synthetic_report(8, "nose_gear")])
    assert judge_expectations(scenario, result, scenario.extensions) == [
        f"{g}: released, but no extension report judged it" for g in ("left_main_gear", "right_main_gear")
    ]
    result.reports.append(synthetic_report(19, "left_main_gear", "right_main_gear"))
    assert judge_expectations(scenario, result, scenario.extensions) == []
    assert set(result.document()) | {"plots"} == {key for (key,) in documented("freefall rig --json", 1)}
    result.reports.append(synthetic_report(20, "nose_gear"))
    assert judge_expectations(scenario, result, scenario.extensions) == [
        "nose_gear: in 2 extension reports, where one was due"
    ]
    # after a reset, only the reports stamped after it count for the gears released after it
    again = parse_scenario(
        {"timeline": [*timeline[:1], {"at": 9, "reset": True}, {"at": 10, "release": "all"}]}, "t", "t"
    )
    result = ScenarioResult(again, "fast", Path("bag"), reports=[synthetic_report(8, "nose_gear")], reset_stamps=[9.5])
    assert judge_expectations(again, result, again.extensions) == [
        "expected at least 2 extension report(s), got 1",
        *(f"{g}: released (after reset 1), but no extension report judged it" for g in sorted(GEAR_IDS)),
    ]


def rig_processes(marker: str) -> list[psutil.Process]:
    found = []
    for proc in psutil.process_iter(["cmdline"]):
        try:
            if any(marker in part for part in proc.info["cmdline"] or []):
                found.append(proc)
        except psutil.Error:
            pass
    return found


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_killing_the_runner_leaves_no_node_and_a_bag_that_opens(tmp_path, sig):
    from rosbags.rosbag2 import Reader

    bag = tmp_path / "bag"
    runner = subprocess.Popen(
        [sys.executable, "-m", "freefall_cli", "rig", "--mode", "realtime", "--bag", str(bag), "--no-plots"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        deadline = time.monotonic() + 30

        def recorded() -> int:
            return sum(f.stat().st_size for f in bag.glob("*.mcap"))

        while recorded() < 50_000 and time.monotonic() < deadline:  # the sim's states are flowing in
            time.sleep(0.1)
        time.sleep(1.0)
        assert runner.poll() is None
        assert rig_processes(str(tmp_path)), "the monitor should be running with the bag's directory"
        runner.send_signal(sig)
        runner.wait(timeout=30)
    finally:
        if runner.poll() is None:
            runner.kill()
    deadline = time.monotonic() + 10
    while rig_processes(str(tmp_path)) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not rig_processes(str(tmp_path))
    with Reader(bag) as reader:  # the bag opens as it is: the monitor closed it on the signal
        assert reader.message_count > 100


@pytest.mark.unit
def test_an_extensions_entry_replaces_what_it_gives_and_keeps_the_rest():
    timeline = [{"at": 1, "release": "all"}, {"at": 20, "reset": True}, {"at": 21, "release": "all"}]
    expect = {"passed": False, "gears": {"nose_gear": {"locked": False}}, "extensions": [{}, {"passed": True}]}
    scenario = parse_scenario({"timeline": timeline, "expect": expect}, "t", "t")
    first, second = scenario.expectation(0), scenario.expectation(1)
    assert (first.passed, second.passed) == (False, True)
    assert first.gears == second.gears == scenario.expect_gears and not first.gears["nose_gear"].locked
    without = parse_scenario({"timeline": timeline, "expect": {"passed": False}}, "t", "t")
    assert [without.expectation(i).passed for i in (0, 1)] == [False, False]  # the top level holds for each


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("timeline: []\n", ["line 1", "'timeline'", "non-empty"]),
        ("timeline:\n  - {at: 1.0, release: [tail_gear]}\n", ["line 2", "'release'", "tail_gear"]),
        ("timeline:\n  - {at: -1, release: all}\n", ["line 2", "'at'", "[0, 3600]"]),
        ("timeline:\n  - {at: 1, release: all}\nflight_condition:\n  roll: 2.0\n", ["line 4", "'roll'", "[-1.0472"]),
        ("timeline:\n  - {at: 1, fault: {gear: nose_gear, type: CLOG}}\n", ["line 2", "'type'", "RESTRICTOR_CLOG"]),
        (
            "timeline:\n  - {at: 1, fault: {gear: nose_gear, type: RESTRICTOR_CLOG, magnitude: 3}}\n",
            ["'magnitude'", "(0, 1]"],
        ),
        (
            "timeline:\n  - {at: 1, release: all}\nparameters:\n  fluid.temperatur: 3\n",
            ["fluid.temperatur", "did you mean"],
        ),
        (
            "timeline:\n  - {at: 1, release: all}\nexpect:\n  gears:\n    nose_gear: {time: [9, 3]}\n",
            ["line 5", "'time'", "empty"],
        ),
        ("timeline:\n  - {at: 1, release: all}\nexpect:\n  indication: {must: [GEAR UP]}\n", ["'must'", "GEAR UP"]),
        (
            "timeline:\n  - {at: 1, release: all}\nexpect:\n  extensions: [{}, {}]\n",
            ["line 4", "'extensions'", "one entry per extension report", "(1:"],
        ),
        (
            "timeline:\n  - {at: 1, release: all}\nexpect:\n  reports: 1\n  extensions:\n    - {pased: true}\n",
            ["line 6", "'pased'", "allowed: passed, gears"],
        ),
        ("timline:\n  - {at: 1, release: all}\n", ["line 1", "'timline'", "allowed"]),
        ("timeline:\n  - {at: 1, release: all\n", ["not valid YAML"]),
    ],
)
def test_bad_scenarios_are_refused_with_line_and_field(tmp_path, text, words):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError) as err:
        load_scenario(path)
    for word in words:
        assert word in str(err.value)


@pytest.mark.unit
def test_numbers_with_an_exponent_are_numbers_in_a_scenario(tmp_path):
    """YAML 1.1 reads 2e0 (no dot) and 8.0e1 (an unsigned exponent) as text: such a scenario was refused with
    "'at' must be a finite number, not '2e0'". Quoted, a number stays text, and is refused."""
    path = tmp_path / "exp.yaml"
    path.write_text("timeline:\n  - {at: 2e0, release: all}\nflight_condition: {true_airspeed: 8.0e1}\n")
    scenario = load_scenario(path)
    assert [event.at for event in scenario.timeline] == [2.0]
    assert scenario.flight_condition == {"true_airspeed": 80.0}
    path.write_text("timeline:\n  - {at: '2e0', release: all}\n")
    with pytest.raises(ScenarioError, match="'at' must be a finite number"):
        load_scenario(path)


def test_cli_refuses_a_bad_scenario_before_starting_anything(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("timeline:\n  - {at: 1, release: [tail_gear]}\n")
    began = time.monotonic()
    result = subprocess.run(
        [sys.executable, "-m", "freefall_cli", "rig", "--scenario", str(path)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert result.returncode == 2
    assert "line 2" in result.stderr and "tail_gear" in result.stderr
    assert time.monotonic() - began < 10
