"""The valves of a gear's lines against hand calculations: each restriction topology, the refill check valve,
Coulomb friction and the paper-literal pressure law (no ROS, no solver)."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from freefall_sim.model.gear import COULOMB_SMOOTHING, GearBody
from freefall_sim.model.hydraulics import Storage
from freefall_sim.model.orifice import Orifice
from freefall_sim.model.params import load_nominal
from freefall_sim.model.system import FreefallSystem
from freefall_sim.model.valves import SNUBBER_CLOSING, RefillValve, Restriction, sharp_flow

pytestmark = pytest.mark.unit

NOMINAL = load_nominal()
FLUID = FreefallSystem(NOMINAL, NOMINAL.nominal_flight()).fluid  # the nominal fluid at 20 C
FLOWS = [3e-4, 1e-4, 1e-5, 1e-7, -1e-7, -1e-5, -1e-4, -3e-4]  # m^3/s, + out of the actuator
CRACKING, FULL_OPEN = 0.2e5, 1.0e5  # Pa


def restriction(topology: str, restrictor: float = 3.2e-3, parallel: float = 5.0e-3, **options) -> Restriction:
    r = Restriction(
        Orifice(restrictor),
        topology,
        Orifice(parallel),
        cracking_pressure=CRACKING,
        full_open_pressure=FULL_OPEN,
        **options,
    )
    r.bind(FLUID)
    return r


def restrictor_share(r: Restriction, drop: float) -> float:
    """The restrictor's flow (m^3/s) at a pressure drop (Pa), by inverting its own law numerically."""
    if drop == 0.0:
        return 0.0
    bound = 1.0 if drop > 0 else -1.0
    return brentq(lambda q: r.restrictor.pressure_drop(q) - drop, 0.0, bound, xtol=1e-16, rtol=1e-14)


@pytest.mark.parametrize("drop", [1e-3, 1.0, 1e3, 1e5, 2e7, -1e5, -1.0])
def test_sharp_flow_inverts_the_orifice_law(drop):
    orifice = Orifice(4.0e-3)
    orifice.bind(FLUID)
    flow = sharp_flow(drop, orifice.k_turbulent, orifice.q_laminar)
    assert orifice.pressure_drop(flow) == pytest.approx(drop, rel=1e-10)


def test_series_is_the_restrictor_alone():
    r = restriction("series")
    for flow in FLOWS:
        assert r.pressure_drop(flow) == r.restrictor.pressure_drop(flow)


@pytest.mark.parametrize("flow", FLOWS)
def test_bypass_splits_the_flow_at_one_common_drop(flow):
    r = restriction("bypass", restrictor=0.55e-3, parallel=5.12e-3)
    drop = r.pressure_drop(flow)
    # both paths see that drop, and their flows add up to the line's (continuity)
    assert restrictor_share(r, drop) + r.parallel_flow(drop) == pytest.approx(flow, rel=1e-9)
    assert abs(drop) < abs(r.restrictor.pressure_drop(flow))  # a second path only lowers the drop


def test_two_turbulent_orifices_in_parallel_act_as_their_summed_area():
    r = restriction("bypass", restrictor=3.2e-3, parallel=5.0e-3)
    flow = 3e-3  # m^3/s: both turbulent (Re ~ 1e4-1e5), so drop = k Q^2 with k ~ 1/A^2
    equivalent = Orifice(math.sqrt(3.2e-3**2 + 5.0e-3**2))
    equivalent.bind(FLUID)
    assert r.pressure_drop(flow) == pytest.approx(equivalent.pressure_drop(flow), rel=2e-3)


def test_a_vanishing_bypass_tends_to_the_series_restrictor():
    series = restriction("series")
    gaps = [
        abs(restriction("bypass", parallel=d).pressure_drop(1e-4) / series.pressure_drop(1e-4) - 1.0)
        for d in (2e-3, 1e-3, 0.5e-3, 0.2e-3, 0.1e-3)
    ]
    assert all(b < a for a, b in zip(gaps, gaps[1:]))
    assert gaps[-1] < 2e-3


def test_one_way_restrictor_is_free_one_way_and_damped_the_other():
    for free in ("into_actuator", "out_of_actuator"):
        r = restriction("one_way", free_direction=free)
        free_sign = 1.0 if free == "out_of_actuator" else -1.0
        series = r.restrictor.pressure_drop
        # against the free direction the check valve stays shut: the restrictor alone
        assert r.pressure_drop(-free_sign * 1e-4) == series(-free_sign * 1e-4)
        # in the free direction it opens once the drop passes cracking, and carries most of the flow
        assert abs(r.pressure_drop(free_sign * 1e-3)) < 0.2 * abs(series(free_sign * 1e-3))
        # below cracking it is still shut, whatever the direction
        small = brentq(lambda q, law=series: law(q) - 0.5 * CRACKING, 0.0, 1e-2)
        assert r.pressure_drop(free_sign * small) == pytest.approx(series(free_sign * small), rel=1e-12)


def test_snubber_shuts_its_port_over_the_last_degrees():
    angle = math.radians(80.0)
    r = restriction("snubber", snubber_angle=angle)
    series = r.restrictor.pressure_drop(1e-4)
    open_drops = [r.pressure_drop(1e-4, a) for a in (0.0, 0.5, angle)]
    assert all(d < 0.5 * series for d in open_drops)  # the main port carries the flow before the spear
    covering = [r.pressure_drop(1e-4, angle + f * SNUBBER_CLOSING) for f in (0.0, 0.25, 0.5, 0.75, 1.0)]
    assert all(b > a for a, b in zip(covering, covering[1:]))  # the drop rises as the spear goes in
    assert covering[-1] == series  # covered: only the restrictor remains


def test_refill_valve_opens_from_cracking_and_never_flows_back():
    valve = RefillValve(6.0e-3, CRACKING, FULL_OPEN)
    valve.bind(FLUID)
    manifold = 4.5e5
    assert valve.flow(manifold, manifold + 1e5) == 0.0  # chamber above the manifold: shut
    assert valve.flow(manifold, manifold - 0.9 * CRACKING) == 0.0  # below cracking: shut
    flows = [valve.flow(manifold, manifold - drop) for drop in (0.3e5, 0.6e5, 1.0e5, 2.0e5, 4.0e5)]
    assert all(b > a > 0.0 for a, b in zip(flows, flows[1:]))
    fully_open = Orifice(6.0e-3)
    fully_open.bind(FLUID)
    assert fully_open.pressure_drop(flows[-1]) == pytest.approx(4.0e5, rel=1e-9)  # open: a plain orifice
    absent = RefillValve(0.0, CRACKING, FULL_OPEN)
    absent.bind(FLUID)
    assert absent.flow(manifold, 0.0) == 0.0


def test_coulomb_friction_is_odd_and_saturates_at_its_torque():
    body = GearBody("nose_gear", 0, 0, 220.0, 0.9, 220.0, 1.4, 60.0, 150.0, 0.0, 1.4)
    for omega in (1e-4, 0.05, 1.0):
        assert body.friction(-omega) == pytest.approx(-body.friction(omega), rel=1e-12)
    assert body.friction(0.0) == 0.0
    fast = 50 * COULOMB_SMOOTHING
    assert body.friction(fast) == pytest.approx(60.0 * fast + 150.0, rel=1e-12)
    assert body.friction(fast, multiplier=3.0) == pytest.approx(3.0 * body.friction(fast), rel=1e-12)


def test_paper_literal_storage_has_no_floor():
    literal, floored = Storage(1.5e9, 2000.0, knee=0.0), Storage(1.5e9, 2000.0)
    volume = 1e-3
    for stored in np.linspace(-1e-5, 1e-5, 9):
        assert literal.pressure(stored, volume) == pytest.approx(2000.0 + 1.5e9 * stored / volume, rel=1e-12)
        assert literal.stored_at(literal.pressure(stored, volume), volume) == pytest.approx(stored, abs=1e-18)
    assert literal.pressure(-1e-5, volume) < 0.0 < floored.pressure(-1e-5, volume)  # tension vs a cavity
    # far above the floor both laws agree
    assert literal.pressure(1e-5, volume) == pytest.approx(floored.pressure(1e-5, volume), rel=1e-9)
