"""Each model element against hand calculations from its textbook law (no ROS, no solver)."""

import math

import pytest
from scipy.integrate import quad

from freefall_common.gears import Swing
from freefall_sim.model.actuator import Actuator
from freefall_sim.model.aero import PHASE_BLEND_HALF_WIDTH
from freefall_sim.model.atmosphere import isa
from freefall_sim.model.fluid import effective_bulk_modulus, wall_bulk_modulus
from freefall_sim.model.gear import GearBody
from freefall_sim.model.hydraulics import Storage
from freefall_sim.model.orifice import SHARP_EDGED_CD, Orifice, cd_long_orifice
from freefall_sim.model.params import NOMINAL_FILE, load_nominal, load_parameters
from freefall_sim.model.system import FreefallSystem, build_gear
from freefall_sim.model.tube import Tube

pytestmark = pytest.mark.unit

NOMINAL = load_nominal()


def fluid_at(temperature: float):
    system = FreefallSystem(NOMINAL.with_values({"fluid.temperature": temperature}, "test"), NOMINAL.nominal_flight())
    return system.fluid


# ----- atmosphere ------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("altitude", "temperature", "pressure", "density"),
    [
        (0.0, 288.15, 101325.0, 1.2250),  # ICAO Doc 7488 table values
        (1524.0, 278.244, 84307.0, 1.0556),
        (11000.0, 216.65, 22632.0, 0.36392),
        (15000.0, 216.65, 12044.6, 0.19367),
    ],
)
def test_isa_matches_the_standard_table(altitude, temperature, pressure, density):
    t, p, rho = isa(altitude)
    assert t == pytest.approx(temperature, abs=0.01)
    assert p == pytest.approx(pressure, rel=2e-4)
    assert rho == pytest.approx(density, rel=5e-4)


def test_isa_refuses_altitudes_outside_its_model():
    with pytest.raises(ValueError, match="pressure_altitude"):
        isa(25000.0)


# ----- fluid -----------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("temperature", "centistokes"),
    [
        (-40.0, 416.0),
        (0.0, 43.0),
        (20.0, 21.0),
        (40.0, 12.0),  # the Simscape stock-fluid table for 5606
    ],
)
def test_mil_prf_5606_file_reproduces_its_fluid_table(temperature, centistokes):
    params = load_parameters(NOMINAL_FILE.parent / "mil_prf_5606.yaml")
    assert params.value("fluid.name") == "MIL-PRF-5606"
    fluid = FreefallSystem(params, params.nominal_flight()).fluid_model
    assert fluid.kinematic_viscosity(temperature) * 1e6 == pytest.approx(centistokes, rel=0.04)
    assert fluid.kinematic_viscosity(-40.0) * 1e6 <= 600.0  # MIL-PRF-5606: <= 600 cSt at -40 C


def test_fluid_gets_thinner_and_lighter_as_it_warms():
    states = [fluid_at(t) for t in (-40.0, -10.0, 20.0, 50.0, 70.0)]
    for colder, warmer in zip(states, states[1:]):
        assert warmer.dynamic_viscosity < colder.dynamic_viscosity
        assert warmer.density < colder.density
        assert warmer.dynamic_viscosity == pytest.approx(warmer.kinematic_viscosity * warmer.density)


def test_effective_bulk_modulus_eqs_2_and_3_by_hand():
    # 3/8 in x 0.025 in CRES tube: d = 8.255 mm, e = 0.635 mm, E = 193 GPa, nu = 0.29
    d, e, young, nu = 8.255e-3, 0.635e-3, 1.93e11, 0.29
    by_hand = 0.5 * young * 4 * e * (d + e) / ((1 + nu) * (d + 2 * e) ** 2 + (1 - nu) * d**2)
    assert wall_bulk_modulus(d, e, young, nu) == pytest.approx(by_hand, rel=1e-12)
    assert by_hand == pytest.approx(1.317e10, rel=0.002)  # the number worked out on paper
    beta = effective_bulk_modulus(1.79e9, by_hand)
    assert beta == pytest.approx(1.0 / (1 / 1.79e9 + 1 / by_hand), rel=1e-12)
    assert beta < 1.79e9  # a compliant wall always softens the liquid
    assert effective_bulk_modulus(1.79e9, 1e30) == pytest.approx(1.79e9)  # rigid wall: the liquid's


# ----- orifices --------------------------------------------------------------------------------------
def bound(orifice: Orifice, temperature: float = 20.0) -> Orifice:
    orifice.bind(fluid_at(temperature))
    return orifice


def test_sharp_orifice_is_the_orifice_law_at_turbulent_flow():
    fluid = fluid_at(20.0)
    orifice = bound(Orifice(3.2e-3))
    area = math.pi / 4 * 3.2e-3**2
    flow = 1e-4  # m^3/s, Re ~ 2,800
    by_hand = fluid.density / 2 * (flow / (SHARP_EDGED_CD * area)) ** 2
    assert orifice.pressure_drop(flow) == pytest.approx(by_hand, rel=1e-4)
    assert orifice.pressure_drop(-flow) == pytest.approx(-by_hand, rel=1e-4)  # flow reversal
    assert orifice.discharge_coefficient(flow) == pytest.approx(0.6, rel=1e-4)


def test_sharp_orifice_turns_laminar_with_finite_slope_near_zero_flow():
    orifice = bound(Orifice(3.2e-3))
    tiny = orifice.q_laminar * 1e-3
    slope = orifice.pressure_drop(tiny) / tiny
    assert slope == pytest.approx(orifice.k_turbulent * orifice.q_laminar, rel=1e-5)  # dp = (k Q_lam) Q
    # Cd -> delta sqrt(Re) (Merritt) in the laminar limit
    reynolds = orifice.re_per_flow * tiny
    assert orifice.discharge_coefficient(tiny) == pytest.approx(0.2 * math.sqrt(reynolds), rel=1e-3)


@pytest.mark.parametrize(
    ("ratio", "expected"),
    [
        (500.0, (1.5 + 13.74 * math.sqrt(1 / 500.0)) ** -0.5),  # Eq. (12), D Re / L > 50
        (10.0, 1.0 / math.sqrt(2.28 + 64.0 / 10.0)),  # Eq. (13), D Re / L < 50
    ],
)
def test_length_dependent_cd_eqs_12_13_by_hand(ratio, expected):
    diameter, length = 3.2e-3, 6.0e-3
    reynolds = ratio * length / diameter
    assert cd_long_orifice(diameter, length, reynolds) == pytest.approx(expected, rel=1e-12)


def test_length_dependent_cd_is_continuous_across_its_regime_boundary():
    diameter, length = 3.2e-3, 6.0e-3
    ratios = [20.0 + 0.05 * i for i in range(1000)]
    values = [cd_long_orifice(diameter, length, r * length / diameter) for r in ratios]
    jumps = [abs(b - a) for a, b in zip(values, values[1:])]
    assert max(jumps) < 1e-3  # no step anywhere, the blend included (unblended, the branches differ by ~0.015)
    assert all(b >= a for a, b in zip(values, values[1:]))  # Cd rises with Re


def test_length_dependent_orifice_reynolds_eq_14_and_drop():
    fluid = fluid_at(20.0)
    orifice = bound(Orifice(3.2e-3, 6.0e-3))
    flow = 5e-5
    reynolds = 4 * fluid.density * flow / (fluid.dynamic_viscosity * math.pi * 3.2e-3)  # Eq. (14)
    cd = cd_long_orifice(3.2e-3, 6.0e-3, reynolds)
    area = math.pi / 4 * 3.2e-3**2
    assert orifice.pressure_drop(flow) == pytest.approx(fluid.density / 2 * (flow / (cd * area)) ** 2, rel=1e-12)


def test_clogged_orifice_keeps_the_area_fraction():
    clear = bound(Orifice(3.2e-3))
    clogged = Orifice(3.2e-3, area_fraction=0.25)
    bound(clogged)
    assert clogged.area == pytest.approx(0.25 * clear.area)
    assert clogged.pressure_drop(1e-4) == pytest.approx(16 * clear.pressure_drop(1e-4), rel=0.01)


# ----- tubes -----------------------------------------------------------------------------------------
def bound_tube(length=7.0, diameter=8.255e-3, temperature=20.0) -> Tube:
    tube = Tube(length, diameter, 0.635e-3, 1.93e11, 0.29)
    tube.bind(fluid_at(temperature))
    return tube


def test_tube_friction_laminar_64_over_re_and_blasius_by_hand():
    fluid = fluid_at(20.0)
    tube = bound_tube()
    area = math.pi / 4 * 8.255e-3**2
    for reynolds, factor in ((1000.0, 64.0 / 1000.0), (10000.0, 0.3164 * 10000.0**-0.25)):
        velocity = reynolds * fluid.kinematic_viscosity / 8.255e-3
        flow = velocity * area
        darcy = factor * 7.0 / 8.255e-3 * fluid.density * velocity**2 / 2  # Eq. (8)
        drop, _ = tube.friction_and_inertance(flow)
        assert tube.reynolds(flow) == pytest.approx(reynolds)
        assert drop == pytest.approx(darcy, rel=1e-9)
        assert tube.friction_and_inertance(-flow)[0] == pytest.approx(-darcy, rel=1e-9)


def test_tube_inertance_eqs_6_7_and_continuity_through_transition():
    fluid = fluid_at(20.0)
    tube = bound_tube()
    area = math.pi / 4 * 8.255e-3**2
    per_re = fluid.kinematic_viscosity / 8.255e-3 * area
    assert tube.friction_and_inertance(1000 * per_re)[1] == pytest.approx(4 * fluid.density * 7.0 / (3 * area))
    assert tube.friction_and_inertance(5000 * per_re)[1] == pytest.approx(fluid.density * 7.0 / area)
    res = [1500.0 + i for i in range(3001)]
    drops = [tube.friction_and_inertance(r * per_re)[0] for r in res]
    inertances = [tube.friction_and_inertance(r * per_re)[1] for r in res]
    assert max(abs(b - a) for a, b in zip(drops, drops[1:])) < 1e-3 * max(drops)
    assert max(abs(b - a) for a, b in zip(inertances, inertances[1:])) < 1e-3 * inertances[0]


def test_tube_compliance_eq_1():
    tube = bound_tube()
    assert tube.compliance == pytest.approx(tube.volume / tube.bulk_modulus)
    assert tube.volume == pytest.approx(math.pi / 4 * 8.255e-3**2 * 7.0)


# ----- storage (chamber continuity, cavitation floor) -------------------------------------------------
def test_storage_is_linear_compressibility_above_the_floor_and_never_below_it():
    storage = Storage(1.5e9, 2000.0)
    volume = 1e-3
    stored = storage.stored_at(50e5, volume)
    assert stored == pytest.approx((50e5 - 2000.0) * volume / 1.5e9, rel=1e-9)
    assert storage.pressure(stored, volume) == pytest.approx(50e5, rel=1e-9)
    # dP = beta dV / V above the floor (Eqs 15-16)
    dv = 1e-9
    assert storage.pressure(stored + dv, volume) - storage.pressure(stored, volume) == pytest.approx(
        1.5e9 * dv / volume, rel=1e-6
    )
    pressures = [storage.pressure(-(10.0**-k), volume) for k in range(12, 2, -1)]  # growing cavity
    assert all(p >= 2000.0 for p in pressures)
    assert all(b <= a for a, b in zip(pressures, pressures[1:]))
    assert storage.pressure(-1e-6, volume) == pytest.approx(2000.0, abs=1.0)  # a 1 ml cavity sits on the floor


# ----- actuator geometry ------------------------------------------------------------------------------
@pytest.mark.parametrize("gear_id", ["nose_gear", "left_main_gear"])
def test_torque_arm_is_the_derivative_of_the_stroke(gear_id):
    actuator = build_gear(NOMINAL, gear_id).actuator
    h = 1e-6
    for k in range(1, 90, 7):
        alpha = math.radians(k)
        ds = (actuator.stroke_and_rate(alpha + h)[0] - actuator.stroke_and_rate(alpha - h)[0]) / (2 * h)
        assert actuator.stroke_and_rate(alpha)[1] == pytest.approx(ds, rel=1e-6)
        # the extend chamber grows, the retract chamber shrinks, each by its area times the stroke
        v0, v1 = (
            actuator.chamber_volumes(actuator.stroke_and_rate(alpha - h)[0]),
            actuator.chamber_volumes(actuator.stroke_and_rate(alpha + h)[0]),
        )
        assert (v1[0] - v0[0]) / (2 * h) == pytest.approx(actuator.extend_area * ds, rel=1e-5)
        assert (v1[1] - v0[1]) / (2 * h) == pytest.approx(-actuator.retract_area * ds, rel=1e-5)


def test_nose_actuator_lengthens_and_main_shortens_as_documented():
    nose = build_gear(NOMINAL, "nose_gear").actuator
    main = build_gear(NOMINAL, "left_main_gear").actuator
    assert nose.lengthens and nose.extend_area > nose.retract_area  # cap side fills (Eq. 22)
    assert not main.lengthens and main.extend_area < main.retract_area  # annulus fills (Eq. 23)


def test_actuator_geometry_near_toggle_is_refused_naming_the_keys():
    from freefall_sim.model.params import ParameterError

    with pytest.raises(ParameterError, match="actuator_structure_x"):
        Actuator("nose_gear", 0.05, 0.025, 2e-5, 4e-3, 0.0, 0.0, 0.2, 0.0, 0.8, 0.0)


# ----- gear body and drag -----------------------------------------------------------------------------
def test_weight_torque_integrates_to_the_potential_drop_and_mirrors_under_roll():
    left = GearBody("left_main_gear", Swing.LATERAL, 1, 600.0, 1.3, 1200.0, 2.0, 0.0, 0.0, 0.0, 1.4)
    right = GearBody("right_main_gear", Swing.LATERAL, -1, 600.0, 1.3, 1200.0, 2.0, 0.0, 0.0, 0.0, 1.4)
    nose = GearBody("nose_gear", Swing.LONGITUDINAL, 0, 220.0, 0.9, 220.0, 1.4, 0.0, 0.0, 0.0, 1.4)
    for body in (left, nose):
        work, _ = quad(lambda a, body=body: body.weight_torque(a, 9.80665, 1.3, 0.2, 0.07), 0.0, 1.4)
        assert body.potential_drop(1.4, 9.80665, 1.3, 0.2, 0.07) == pytest.approx(work, rel=1e-10)
    for alpha in (0.1, 0.7, 1.5):
        assert left.weight_torque(alpha, 9.81, 1.0, 0.3, 0.0) == pytest.approx(
            right.weight_torque(alpha, 9.81, 1.0, -0.3, 0.0)
        )
        assert left.weight_torque(alpha, 9.81, 1.0, 0.3, 0.0) != pytest.approx(
            right.weight_torque(alpha, 9.81, 1.0, 0.3, 0.0)
        )
    # Eq. (17) at zero pitch and roll: m g a cos(alpha), scaled by the load factor
    assert nose.weight_torque(0.5, 9.81, 1.5, 0.0, 0.0) == pytest.approx(1.5 * 220 * 9.81 * 0.9 * math.cos(0.5))


def test_nose_drag_torque_phases_eqs_25_28():
    drag = build_gear(NOMINAL, "nose_gear").drag
    q, aoa = 0.5 * 1.0556 * 90.0**2, 0.0698
    wheels, cylinder, rectangle = drag.drag_areas()
    a1, a2 = drag.exposure_start_angle, drag.wheels_out_angle
    assert drag.torque(a1 - 2 * PHASE_BLEND_HALF_WIDTH, q, aoa) == 0.0  # inside the bay
    mid = 0.5 * (a1 + a2)  # Eq. (25): wheel drag with the rectangular profile
    eq25 = q * wheels * (drag.length * a1 + drag.wheel_diameter / 2 * (1 + (mid - a1) / (a2 - a1)))
    assert drag.torque(mid, q, aoa) == pytest.approx(eq25, rel=1e-12)
    alpha = 1.2  # Eqs (24), (26)-(28): whole gear, triangular profile
    d = drag.profile_length(alpha)
    force = q * (wheels + (cylinder + rectangle) * math.sin(alpha - aoa) ** 3)
    eq26 = force * (drag.length + drag.wheel_diameter / 2 - d / 3) * math.sin(alpha - aoa)
    assert drag.torque(alpha, q, aoa) == pytest.approx(eq26, rel=1e-12)
    # the blended phase changes leave no step
    angles = [a1 - 0.05 + 1e-4 * i for i in range(int((a2 - a1 + 0.1) / 1e-4))]
    torques = [drag.torque(a, q, aoa) for a in angles]
    assert max(abs(b - a) for a, b in zip(torques, torques[1:])) < 0.01 * max(torques)
    assert drag.torque(alpha, 0.0, aoa) == 0.0
