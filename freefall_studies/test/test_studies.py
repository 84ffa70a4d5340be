"""Optimisation (the paper's Section 5) and envelope sweeps on the model, with the monitor's checks."""

import contextlib

import pytest

from freefall_studies.cases import StudyError
from freefall_studies.optimization import (
    PAPER_ENERGY_FRACTION,
    PAPER_RESTRICTORS,
    PAPER_TIME_BOUND,
    Constraint,
    Study,
    Variable,
    load_study,
    optimize,
    paper_study,
    parse_variable,
)
from freefall_studies.sweep import lhs_cases, parse_axis, run_sweep

pytestmark = pytest.mark.unit


@pytest.fixture(scope="module")
def paper_optimum():
    return optimize(paper_study())


def test_paper_study_reproduces_the_papers_restrictor_optimum(paper_optimum):
    result = paper_optimum
    assert result.success, result.message
    # the paper: both restrictors 3.2 -> 0.55275 mm, 11.7 % less lock energy, within the time bound
    for key in PAPER_RESTRICTORS:
        assert 0.45e-3 <= result.optimum[key] <= 0.70e-3, key
    reduction = 1.0 - result.final["objective"] / result.initial["objective"]
    assert 0.102 <= reduction <= 0.132
    assert result.final["gears"]["nose_gear"]["extension_time"] <= PAPER_TIME_BOUND
    # a feasibility search stops at its first feasible design: every iterate before it violated a bound
    energies = [row["objective"] for row in result.iterations]
    bound = PAPER_ENERGY_FRACTION * energies[0]
    assert all(e > bound - 1e-3 for e in energies[:-1]) and energies[-1] <= bound + 1e-3
    assert all(b < a for a, b in zip(energies, energies[1:]))  # each step lowered the violation


def test_untied_restrictor_1_stays_put_because_its_chamber_cavitates(paper_optimum):
    untied = optimize(paper_study(tied=False))
    assert untied.success, untied.message
    extend, retract = PAPER_RESTRICTORS
    # the gradient has (almost) no component along restrictor 1: the search moves restrictor 2 alone ...
    assert untied.optimum[extend] > 3.0e-3
    assert 0.45e-3 <= untied.optimum[retract] <= 0.70e-3
    # ... to the same lock energy
    assert untied.final["objective"] == pytest.approx(paper_optimum.final["objective"], rel=2e-3)


def test_minimisation_goes_at_least_as_low_as_the_feasibility_search(paper_optimum):
    study = paper_study()
    study.method = "minimize"
    lowest = optimize(study)
    assert lowest.success, lowest.message
    assert lowest.final["objective"] <= paper_optimum.final["objective"] + 1e-6
    assert all(margin >= -1e-6 for margin in lowest.final["margins"].values())


def test_a_variable_can_tie_several_parameters():
    variable = parse_variable("nose_gear.restrictor_extend_diameter, nose_gear.restrictor_retract_diameter=1e-3:4e-3")
    assert variable.keys == PAPER_RESTRICTORS
    assert variable.initial == pytest.approx(3.2e-3)
    with pytest.raises(StudyError, match="nose_gear.bogus"):
        parse_variable("nose_gear.restrictor_extend_diameter,nose_gear.bogus=1e-3:4e-3")


def test_all_gear_study_minimizes_the_largest_lock_energy():
    study = Study(
        variables=[
            Variable("nose_gear.restrictor_retract_diameter", 2.0e-3, 4.0e-3, 3.2e-3),
            Variable("left_main_gear.restrictor_retract_diameter", 2.0e-3, 4.0e-3, 3.2e-3),
        ],
        objective="max(kinetic_energy_at_lock)",
        constraints=[
            Constraint("max(extension_time)", "max", 9.0),
            Constraint("min(kinetic_energy_at_lock)", "min", 5.0),
        ],
        gear_ids=("nose_gear", "left_main_gear"),
    )
    result = optimize(study, max_iterations=25)
    assert result.success, result.message
    gears = result.final["gears"]
    assert max(g["kinetic_energy_at_lock"] for g in gears.values()) < result.initial["objective"]
    assert max(g["extension_time"] for g in gears.values()) <= 9.0 + 1e-3


@pytest.mark.parametrize(
    ("text", "words"),
    [
        (
            "variables: {nose_gear.restrictor_diameter: [1e-3, 2e-3]}\nminimize: max(extension_time)\n",
            ["nose_gear.restrictor_diameter", "unknown parameter"],
        ),
        (
            "variables: {nose_gear.restrictor_retract_diameter: [3e-3, 2e-3]}\nminimize: max(extension_time)\n",
            ["empty bounds"],
        ),
        (
            "variables: {nose_gear.restrictor_retract_diameter: [1e-3, 4e-3]}\nminimize: max(extension_time)\n"
            "constraints: ['max(extension_time)<=5', 'max(extension_time)>=8']\n",
            ["infeasible", "max(extension_time)"],
        ),
        ("variables: {nose_gear.restrictor_retract_diameter: [1e-3, 4e-3]}\nminimize: max(lock_time)\n", ["lock_time"]),
        ("variables: {nose_gear.restrictor_retract_diameter: [1e-3, 4e-3]}\n", ["minimize"]),
    ],
)
def test_bad_study_files_are_refused_with_the_reason(tmp_path, text, words):
    path = tmp_path / "study.yaml"
    path.write_text(text)
    with pytest.raises(StudyError) as err:
        load_study(str(path))
    for word in words:
        assert word in str(err.value)


def test_parallel_and_dask_sweeps_give_the_serial_numbers(tmp_path):
    import dask
    from dask.distributed import LocalCluster

    points = lhs_cases([parse_axis("load_factor=0.8:1.3"), parse_axis("pitch-deg=0:8")], 4, seed=7)
    serial = run_sweep(points, workers=1)
    parallel = run_sweep(points, workers=2)
    scratch = dask.config.set({"temporary-directory": str(tmp_path)})  # not a dask-scratch-space left in /tmp
    with scratch, LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        on_dask = run_sweep(points, scheduler=cluster.scheduler_address)
    assert serial.cases == parallel.cases == on_dask.cases
    assert serial.fingerprint == on_dask.fingerprint


def test_latin_hypercube_is_reproducible_and_fills_every_stratum():
    axes = [parse_axis("airspeed=60:130"), parse_axis("altitude=0:4500")]
    first, again, other = lhs_cases(axes, 10, 3), lhs_cases(axes, 10, 3), lhs_cases(axes, 10, 4)
    assert first == again and first != other
    strata = sorted(int((p["airspeed"] - 60) / 7.0) for p in first)
    assert strata == list(range(10))  # one sample per tenth of the range


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("speed=1:2", ["speed", "airspeed"]),
        ("airspeed=130:60", ["empty range"]),
        ("roll-deg=-80:80", ["roll", "allowed"]),
        ("temperature=-60:20", ["temperature", "[-40, 70]"]),
    ],
)
def test_bad_sweep_axes_are_refused(text, words):
    with pytest.raises(StudyError) as err:
        parse_axis(text)
    for word in words:
        assert word in str(err.value)


def test_actuator_sizing_meets_its_margin_and_sets_the_nominal_bores():
    from freefall_sim.model import load_nominal
    from freefall_sim.model.system import build_gear
    from freefall_studies.sizing import rounded_up, size_actuator

    nominal = load_nominal()
    for gear_id in ("nose_gear", "left_main_gear"):
        sizing = size_actuator(nominal, gear_id)
        assert nominal.number(f"{gear_id}.actuator_bore") == pytest.approx(rounded_up(sizing.bore), abs=1e-9)
        # the torque is linear in the retracting area, so twice the margin needs exactly twice the area
        double = size_actuator(nominal, gear_id, margin=4.0)

        def area(bore: float, gear_id: str = gear_id) -> float:
            return build_gear(
                nominal.with_values({f"{gear_id}.actuator_bore": bore}, "t"), gear_id
            ).actuator.retract_area

        assert area(double.bore) / area(sizing.bore) == pytest.approx(2.0, rel=1e-4)


def test_a_sweep_on_a_dask_cluster_started_from_the_command_line_gives_the_local_numbers():
    """A scheduler and two worker processes, started with the dask command as the README says, on loopback over
    TCP."""
    import dask
    from dask.distributed import Client

    from freefall_studies.cluster import loopback_cluster
    from freefall_studies.worker import model_loaded

    points = lhs_cases([parse_axis("airspeed=60:130"), parse_axis("roll-deg=-4:4")], 12, seed=11)
    with loopback_cluster(2) as address:
        assert address.startswith("tcp://127.0.0.1:")
        with Client(address) as client:  # the preload loaded the compiled model before any task
            assert list(client.run(model_loaded).values()) == [True, True]
            # and every process of the cluster runs on the rig's Dask settings (no 10 ms profiler)
            profiler = "distributed.worker.profile.enabled"
            assert list(client.run(dask.config.get, profiler).values()) == [False, False]
            assert client.run_on_scheduler(dask.config.get, "distributed.admin.tick.interval") == "200ms"
        on_cluster = run_sweep(points, scheduler=address)
    local = run_sweep(points, workers=1)
    assert on_cluster.cases == local.cases  # every case, in order, bit for bit
    assert on_cluster.fingerprint == local.fingerprint


def test_the_rigs_dask_settings_yield_to_a_users_own(tmp_path):
    """The rig's settings sit in the lowest place Dask reads: a user's ~/.config/dask and DASK_* variables win."""
    import os
    import subprocess
    import sys

    ask = [sys.executable, "-c", "import dask; print(dask.config.get('distributed.admin.tick.interval'))"]

    def tick_interval(**env: str) -> str:
        clean = {k: v for k, v in os.environ.items() if not k.startswith("DASK_")}
        return subprocess.run(ask, env={**clean, **env}, capture_output=True, text=True, check=True).stdout.strip()

    home = tmp_path / "home"
    assert tick_interval(HOME=str(home)) == "200ms"  # the rig's (Dask's own default is 20ms)
    (home / ".config" / "dask").mkdir(parents=True)
    (home / ".config" / "dask" / "mine.yaml").write_text("distributed:\n  admin:\n    tick:\n      interval: 50ms\n")
    assert tick_interval(HOME=str(home)) == "50ms"
    assert tick_interval(HOME=str(home), DASK_DISTRIBUTED__ADMIN__TICK__INTERVAL="70ms") == "70ms"


def test_batches_cover_every_case_once_in_order():
    from freefall_studies.cases import CaseSpec
    from freefall_studies.sweep import MAX_BATCH, batched

    specs = [CaseSpec(((f"k{i}", float(i)),)) for i in range(1001)]
    for slots in (1, 2, 7, 64):
        batches = batched(specs, slots)
        assert [s for _, batch in batches for s in batch] == specs
        assert all(first == sum(len(b) for _, b in batches[:k]) for k, (first, _) in enumerate(batches))
        assert max(len(b) for _, b in batches) <= MAX_BATCH


@pytest.mark.parametrize("signal_name", ["SIGINT", "SIGTERM", "SIGKILL"])
def test_a_local_sweep_stopped_or_killed_leaves_no_worker_behind(signal_name):
    """``freefall sweep`` on two local workers, stopped midway: Ctrl-C (SIGINT to its process group) ends it at
    once (status 130, no traceback) and its workers with it; after SIGTERM or SIGKILL its workers end too."""
    import os
    import signal
    import subprocess
    import sys
    import time

    import psutil

    sig = getattr(signal, signal_name)
    argv = [sys.executable, "-m", "freefall_cli", "sweep", "--lhs", "100000", "--range", "airspeed=60:130"]
    sweep = subprocess.Popen(
        [*argv, "--workers", "2"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group, as a shell gives a command
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),  # as a terminal leaves it
    )
    parent = psutil.Process(sweep.pid)
    workers: list[psutil.Process] = []
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not (
            len(workers) == 2 and all(w.cpu_times().user > 0.2 for w in workers)  # running cases
        ):
            workers = parent.children()
            time.sleep(0.1)
        assert len(workers) == 2, "the sweep never started its two workers"
        if sig == signal.SIGINT:
            os.killpg(sweep.pid, sig)
        else:
            sweep.send_signal(sig)
        status = sweep.wait(timeout=30)  # (before: Ctrl-C waited for every case of the sweep)
        _, alive = psutil.wait_procs(workers, timeout=10)
        assert not alive, f"{len(alive)} workers left running after {signal_name} (they lived on for good before)"
        assert status == (130 if sig == signal.SIGINT else -sig)
        assert "Traceback" not in sweep.stderr.read()
    finally:
        for process in [parent, *workers]:
            with contextlib.suppress(psutil.NoSuchProcess):
                process.kill()
        sweep.wait()
