"""Physics of the whole model: calibration, symmetries, trends, energy balance, convergence, limit cases."""

import functools
import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from freefall_common.gears import DOWNLOCK_ANGLE, GEAR_IDS, Phase
from freefall_sim.model import FlightCondition, FreefallSystem, Simulation, load_nominal
from freefall_sim.model.extension import run_extension

pytestmark = pytest.mark.unit

NOMINAL = load_nominal()
NOSE, LEFT, RIGHT = GEAR_IDS


@functools.cache
def extension(overrides: tuple = (), flight: tuple = (), rtol: float | None = None, atol_scale: float = 1.0):
    """Run (cached) with parameter overrides and flight-condition changes given as sorted item tuples."""
    params = NOMINAL.with_values(dict(overrides), "test")
    condition = FlightCondition(**{**params.nominal_flight().as_dict(), **dict(flight)})
    options = {} if rtol is None else {"rtol": rtol}
    return run_extension(params, condition, atol_scale=atol_scale, **options).gears


def times(result) -> dict[str, float]:
    return {g: r.extension_time for g, r in result.items()}


def energies(result) -> dict[str, float]:
    return {g: r.kinetic_energy_at_lock for g, r in result.items()}


def test_nominal_extension_reproduces_the_paper():
    result = extension()
    assert all(r.locked for r in result.values())
    assert result[NOSE].extension_time == pytest.approx(6.86, rel=0.01)  # paper, Section 4
    assert result[LEFT].extension_time == pytest.approx(8.65, rel=0.01)
    assert result[RIGHT].extension_time == pytest.approx(8.65, rel=0.01)
    # the nose gear arrives with markedly more kinetic energy than the mains (paper, Fig. 7)
    assert result[NOSE].kinetic_energy_at_lock > 3 * result[LEFT].kinetic_energy_at_lock


@pytest.mark.parametrize("gear_id", GEAR_IDS)
def test_energy_audit_closes(gear_id):
    audit = extension()[gear_id].audit
    assert abs(audit["residual_fraction"]) < 0.01
    assert audit["weight_work"] > 0 and audit["actuator_work"] < 0 and audit["friction_loss"] > 0
    # the kinetic energy in the audit is the one reported at the lock
    assert audit["kinetic_energy"] == pytest.approx(extension()[gear_id].kinetic_energy_at_lock)


def test_nose_drag_helps_and_mains_have_none():
    result = extension()
    assert result[NOSE].audit["drag_work"] > 0  # a backward-extending gear is pulled open by the airflow
    assert result[LEFT].audit["drag_work"] == 0.0


def test_main_gears_identical_at_zero_roll():
    result = extension(flight=(("roll", 0.0),))
    assert result[LEFT].extension_time == pytest.approx(result[RIGHT].extension_time, rel=1e-9)
    assert result[LEFT].kinetic_energy_at_lock == pytest.approx(result[RIGHT].kinetic_energy_at_lock, rel=1e-6)


def test_main_gears_mirror_under_opposite_roll():
    right_wing_down = extension(flight=(("roll", 0.08),))
    left_wing_down = extension(flight=(("roll", -0.08),))
    # a roll makes the two mains differ ...
    assert abs(right_wing_down[LEFT].extension_time - right_wing_down[RIGHT].extension_time) > 0.05
    # ... and the opposite roll swaps them (to the solver's accuracy: the gears sit at other places in the
    # state vector, so the step sequences differ slightly)
    assert right_wing_down[LEFT].extension_time == pytest.approx(left_wing_down[RIGHT].extension_time, rel=1e-4)
    assert right_wing_down[RIGHT].extension_time == pytest.approx(left_wing_down[LEFT].extension_time, rel=1e-4)
    assert right_wing_down[NOSE].extension_time == pytest.approx(left_wing_down[NOSE].extension_time, rel=1e-4)


def test_too_much_roll_leaves_the_upper_wing_gear_short_of_its_lock():
    # Right wing down: the left gear's last degrees go uphill (cos(alpha + roll) < 0 past 90 deg - roll).
    result = extension(flight=(("roll", 0.25),))
    assert result[RIGHT].locked and result[NOSE].locked
    assert not result[LEFT].locked
    assert result[LEFT].audit["kinetic_energy"] < 1e-3  # it came to rest short of the lock


def test_nose_gear_faster_with_airspeed_mains_unchanged():
    runs = [extension(flight=(("true_airspeed", v),)) for v in (0.0, 60.0, 90.0, 130.0)]
    nose_times = [r[NOSE].extension_time for r in runs]
    assert all(b < a for a, b in zip(nose_times, nose_times[1:]))
    assert nose_times[0] - nose_times[-1] > 0.2
    for r in runs[1:]:
        assert r[LEFT].extension_time == pytest.approx(runs[0][LEFT].extension_time, rel=0.005)


@pytest.mark.parametrize(("which", "floor"), [("retract", "cavitation"), ("retract", "none"), ("extend", "none")])
def test_smaller_restrictors_extend_slower_and_lock_softer(which, floor):
    key = f"nose_gear.restrictor_{which}_diameter"
    runs = [extension(overrides=((key, d), ("fluid.pressure_floor", floor))) for d in (1.0e-3, 2.0e-3, 3.2e-3, 4.0e-3)]
    nose_times = [r[NOSE].extension_time for r in runs]
    nose_energy = [r[NOSE].kinetic_energy_at_lock for r in runs]
    assert all(a > b for a, b in zip(nose_times, nose_times[1:]))
    assert all(a < b for a, b in zip(nose_energy, nose_energy[1:]))


def test_restrictor_1_cannot_brake_a_cavitating_extend_chamber():
    # the nose's extend chamber grows faster than the reservoir's few bar can fill it through the valve port, so
    # it cavitates throughout the fall: its pressure sits on the floor whatever restrictor 1 is, and restrictor 1
    # changes nothing. With the paper-literal law (no floor) the chamber pulls, and restrictor 1 brakes.
    key = "nose_gear.restrictor_extend_diameter"
    floored = [extension(overrides=((key, d),))[NOSE] for d in (1.0e-3, 4.0e-3)]
    assert floored[0].extension_time == pytest.approx(floored[1].extension_time, rel=2e-3)
    literal = [extension(overrides=((key, d), ("fluid.pressure_floor", "none")))[NOSE] for d in (1.0e-3, 4.0e-3)]
    assert literal[0].extension_time > 1.02 * literal[1].extension_time


def test_smaller_main_damper_slows_both_mains():
    small = extension(
        overrides=(
            ("left_main_gear.restrictor_retract_diameter", 2.4e-3),
            ("right_main_gear.restrictor_retract_diameter", 2.4e-3),
        )
    )
    assert small[LEFT].extension_time > extension()[LEFT].extension_time + 0.3
    assert small[LEFT].kinetic_energy_at_lock < extension()[LEFT].kinetic_energy_at_lock


def test_colder_fluid_is_slower():
    runs = [extension(overrides=(("fluid.temperature", t),)) for t in (-40.0, 0.0, 20.0, 60.0)]
    for gear_id in GEAR_IDS:
        gear_times = [r[gear_id].extension_time for r in runs]
        assert all(b < a for a, b in zip(gear_times, gear_times[1:])), gear_id


def test_higher_load_factor_is_faster():
    slow = extension(flight=(("normal_load_factor", 0.7),))
    fast = extension(flight=(("normal_load_factor", 1.5),))
    for gear_id in GEAR_IDS:
        assert fast[gear_id].extension_time < slow[gear_id].extension_time


def test_results_converge_when_tolerances_are_tightened_tenfold():
    loose, tight = extension(), extension(rtol=1e-4, atol_scale=0.1)
    for gear_id in GEAR_IDS:
        assert loose[gear_id].extension_time == pytest.approx(tight[gear_id].extension_time, rel=0.005)
        assert loose[gear_id].kinetic_energy_at_lock == pytest.approx(tight[gear_id].kinetic_energy_at_lock, rel=0.005)
        assert loose[gear_id].peak_pressure == pytest.approx(tight[gear_id].peak_pressure, rel=0.005)


def test_chunked_stepping_gives_the_same_result_as_one_chunk():
    def run(chunk: float) -> list[tuple[str, float, float]]:
        system = FreefallSystem(NOMINAL, NOMINAL.nominal_flight())
        sim = Simulation(system)
        sim.release()
        events = []
        for k in range(1, int(10.0 / chunk) + 1):
            events += sim.advance_to(k * chunk)
        return [(e.gear_id, e.lock_time, e.kinetic_energy_at_lock) for e in events], sim.y.copy()

    coarse, y_coarse = run(2.5)
    fine, y_fine = run(0.01)  # the real-time node's 100 Hz tick
    assert [e[0] for e in coarse] == [e[0] for e in fine]
    for a, b in zip(coarse, fine):
        assert a[1] == pytest.approx(b[1], rel=1e-12, abs=1e-12)
        assert a[2] == pytest.approx(b[2], rel=1e-12)
    np.testing.assert_allclose(y_coarse, y_fine, rtol=1e-12, atol=1e-15)


# ----- limit case: no hydraulics, no drag -> a rigid pendulum ------------------------------------------
def pendulum(friction: float, lock_spring: bool):
    values = {f"{g}.viscous_friction": friction for g in GEAR_IDS} | {f"{g}.coulomb_friction": 0.0 for g in GEAR_IDS}
    if not lock_spring:
        values.update({f"{g}.lock_spring_torque": 0.0 for g in GEAR_IDS})
    params = NOMINAL.with_values(values, "test")
    flight = params.nominal_flight()
    return params, flight, run_extension(params, flight, hydraulics=False, aero=False, rtol=1e-8, atol_scale=1e-3).gears


def test_frictionless_pendulum_matches_the_analytic_quadrature():
    params, flight, result = pendulum(0.0, lock_spring=False)
    system = FreefallSystem(params, flight)
    for gear_id, gear in zip(GEAR_IDS, system.gears):
        body = gear.body

        def potential(alpha: float, body=body) -> float:
            return body.potential_drop(alpha, 9.80665, 1.0, flight.roll, flight.pitch)

        # energy conservation: I w^2 / 2 = W(alpha), so t = integral of d alpha / sqrt(2 W / I)
        # (W ~ c alpha near 0: substitute alpha = u^2 to remove the integrable singularity)
        t_exact, _ = quad(
            lambda u, body=body: 2 * u / math.sqrt(2 * potential(u * u) / body.moment_of_inertia),
            0.0,
            math.sqrt(DOWNLOCK_ANGLE),
            epsabs=1e-12,
            epsrel=1e-10,
        )
        assert result[gear_id].extension_time == pytest.approx(t_exact, rel=1e-5)
        assert result[gear_id].kinetic_energy_at_lock == pytest.approx(potential(DOWNLOCK_ANGLE), rel=1e-5)


def test_damped_pendulum_matches_an_independent_rk45_solution():
    params, flight, result = pendulum(400.0, lock_spring=True)
    system = FreefallSystem(params, flight)
    for gear_id, gear in zip(GEAR_IDS, system.gears):
        body = gear.body

        def rhs(t, y, body=body):
            torque = (
                body.weight_torque(y[0], 9.80665, 1.0, flight.roll, flight.pitch)
                - 400.0 * y[1]
                + body.lock_spring(y[0])
            )
            return [y[1], torque / body.moment_of_inertia]

        def locked(t, y):
            return y[0] - DOWNLOCK_ANGLE

        locked.terminal = True
        reference = solve_ivp(rhs, (0.0, 60.0), [0.0, 0.0], method="RK45", rtol=1e-11, atol=1e-12, events=locked)
        t_lock = reference.t_events[0][0]
        omega = reference.y_events[0][0][1]
        assert result[gear_id].extension_time == pytest.approx(t_lock, rel=1e-5)
        assert result[gear_id].kinetic_energy_at_lock == pytest.approx(
            0.5 * body.moment_of_inertia * omega**2, rel=1e-4
        )
        assert abs(result[gear_id].audit["residual_fraction"]) < 1e-5


@pytest.mark.parametrize("diameter", [3.2e-3, 10e-3])
def test_peaks_are_read_inside_the_steps_up_to_the_lock_and_not_beyond(diameter):
    # reference: the same run's dense output sampled every 0.2 ms up to the lock (the last sample is the lock)
    params = NOMINAL.with_values(
        {"nose_gear.restrictor_retract_diameter": diameter, "nose_gear.restrictor_extend_diameter": diameter}, "test"
    )
    result = run_extension(params, params.nominal_flight(), gear_ids=[NOSE], sample_interval=2e-4)
    nose = result.gears[NOSE]
    time = np.array(result.series["time"])
    before = time <= nose.extension_time
    omega = np.abs(result.series[f"{NOSE}.angular_velocity"])[before]
    pressure = np.maximum(
        result.series[f"{NOSE}.extend_chamber_pressure"], result.series[f"{NOSE}.retract_chamber_pressure"]
    )[before]
    omega_at_lock = math.sqrt(2 * nose.kinetic_energy_at_lock / NOMINAL.number("nose_gear.moment_of_inertia"))
    assert nose.peak_angular_velocity == pytest.approx(max(omega.max(), omega_at_lock), rel=1e-4)
    assert nose.peak_pressure == pytest.approx(pressure.max(), rel=1e-4)


def test_the_outputs_read_each_actuator_as_its_own_laws_give_it():
    """What the sim publishes of each actuator, against the element's own methods at that instant: the force from
    the chamber pressures (Eq. 21), the stroke from the angle, the torque through the actuator's lever."""
    sim = Simulation(FreefallSystem(NOMINAL, NOMINAL.nominal_flight()))
    sim.release()
    moving = 0
    while sim.t < 9.0:
        sim.advance_to(sim.t + 0.05)
        for gear, out in zip(sim.system.gears, sim.outputs()):
            actuator = gear.actuator
            force = actuator.force(out.extend_chamber_pressure, out.retract_chamber_pressure)
            assert out.actuator_force == pytest.approx(force, rel=1e-12, abs=1e-9)
            if out.phase is Phase.IN_TRANSIT:
                stroke, lever = actuator.stroke_and_rate(out.angle)
                assert out.actuator_stroke == pytest.approx(stroke, rel=1e-12)
                assert out.actuator_torque == pytest.approx(force * lever, rel=1e-12, abs=1e-9)
                moving += 1
    assert moving > 200 and all(gear.phase is Phase.DOWNLOCKED for gear in sim.system.gears)


def test_a_static_rig_waits_and_a_later_release_is_the_same_extension_bit_for_bit():
    def locks(release_at: float) -> list[tuple[str, float, float, float, float]]:
        sim = Simulation(FreefallSystem(NOMINAL, NOMINAL.nominal_flight()))
        sim.advance_to(release_at)  # static: the circuit is not connected until the handle is pulled
        assert not sim.live and sim.steps == 0
        sim.release()
        sim.advance_to(release_at + 30.0, until_locked=GEAR_IDS)
        return [
            (e.gear_id, e.extension_time, e.kinetic_energy_at_lock, h.peak_angular_velocity, h.peak_pressure)
            for h in sim.histories
            if (e := h.lock) is not None
        ]

    offline = run_extension(NOMINAL, NOMINAL.nominal_flight()).gears
    expected = [
        (g, r.extension_time, r.kinetic_energy_at_lock, r.peak_angular_velocity, r.peak_pressure)
        for g, r in offline.items()
    ]
    for release_at in (0.0, 0.01, 3.7, 1234.56):
        assert locks(release_at) == expected, release_at
