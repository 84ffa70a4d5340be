"""The energy budget of an extension: it closes, converges, and moves the way each element's physics says."""

import functools

import pytest

from freefall_common.gears import GEAR_IDS
from freefall_sim.model import load_nominal
from freefall_sim.model.budget import HYDRAULIC_TERMS, energy_budget
from freefall_sim.model.extension import run_extension

pytestmark = pytest.mark.unit

NOMINAL = load_nominal()
NOSE, LEFT, _ = GEAR_IDS
DISSIPATIVE = ("restrictions", "lines", "valve_ports", "refill_valve", "leakage")


@functools.cache
def budget(overrides: tuple = (), sample_interval: float = 1e-3) -> dict[str, dict[str, float]]:
    params = NOMINAL.with_values(dict(overrides), "test")
    return energy_budget(params, params.nominal_flight(), sample_interval=sample_interval)


@pytest.mark.parametrize("gear_id", GEAR_IDS)
def test_braking_work_is_accounted_for_element_by_element(gear_id):
    terms = budget()[gear_id]
    braking = -terms["actuator_work"]
    assert braking > 0.9 * terms["weight_work"]  # the fluid takes most of the fall's energy
    assert sum(terms[t] for t in HYDRAULIC_TERMS) == pytest.approx(braking, rel=1e-4)
    assert all(terms[t] >= 0.0 for t in DISSIPATIVE)  # no element gives energy back
    # the mechanical side closes too: the fall's energy is in the kinetic energy at the lock or was taken
    inputs = terms["weight_work"] + terms["drag_work"] + terms["lock_spring_work"]
    assert inputs - braking - terms["friction_loss"] == pytest.approx(terms["kinetic_energy"], abs=0.05)


def test_budget_residual_is_the_solvers_error_and_shrinks_with_its_tolerance():
    params = NOMINAL
    loose = energy_budget(params, params.nominal_flight(), rtol=1e-3)
    tight = energy_budget(params, params.nominal_flight(), rtol=1e-7)
    for gear_id in GEAR_IDS:
        assert abs(tight[gear_id]["residual"]) < 0.1 * abs(loose[gear_id]["residual"]) + 1e-3


def test_budget_converges_as_the_sampling_tightens():
    coarse, fine = budget(sample_interval=4e-3), budget(sample_interval=2.5e-4)
    for gear_id in GEAR_IDS:
        scale = -fine[gear_id]["actuator_work"]
        for term in HYDRAULIC_TERMS:
            assert coarse[gear_id][term] == pytest.approx(fine[gear_id][term], abs=1e-4 * scale)


def test_a_bypass_takes_the_damping_away_from_the_restrictors():
    key = "nose_gear.restrictor_retract_"
    bypassed = budget(((key + "topology", "bypass"), (key + "parallel_diameter", 3.0e-3)))[NOSE]
    series = budget(((key + "topology", "series"),))[NOSE]
    assert bypassed["restrictions"] < 0.8 * series["restrictions"]  # the pair of paths, bypass included
    assert bypassed["kinetic_energy"] > series["kinetic_energy"]  # less damping: it arrives faster
    assert bypassed["lines"] > series["lines"]  # the faster flow loses more in the tubes (~Q^1.75)


def test_a_refill_valve_feeds_the_extend_chamber_from_the_manifold():
    refilled = budget((("nose_gear.refill_valve_diameter", 6.0e-3),))[NOSE]
    assert refilled["refill_valve"] > 0.0
    # fed by the refill valve, the nose's extend chamber no longer cavitates through the fall, so the
    # reservoir's pressure now pushes on both sides of the piston: less of its work brakes the gear
    assert refilled["manifold"] < budget()[NOSE]["manifold"]


def test_the_paper_literal_pressure_law_lets_the_extend_chamber_pull():
    literal = NOMINAL.with_values({"fluid.pressure_floor": "none"}, "test")
    run = run_extension(literal, literal.nominal_flight(), sample_interval=0.01)
    nominal = run_extension(NOMINAL, NOMINAL.nominal_flight())
    # the nose's growing extend chamber would cavitate; without a floor its pressure goes below zero and
    # pulls the piston back, so the nose gear takes longer and arrives slower
    assert min(run.series["nose_gear.extend_chamber_pressure"]) < 0.0
    assert run.gears[NOSE].extension_time > nominal.gears[NOSE].extension_time
    assert run.gears[NOSE].kinetic_energy_at_lock < nominal.gears[NOSE].kinetic_energy_at_lock
    assert abs(run.gears[NOSE].audit["residual_fraction"]) < 1e-3  # the energy still balances
