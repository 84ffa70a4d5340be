"""An example of a user's own test, written only against the documented API (freefall_rig.rig.Rig) and the
pytest fixtures the rig's plugin provides (``rig``, ``rig_factory``)."""

import math


def test_rolled_aircraft_still_gets_every_gear_down(rig):
    rig.set_flight_condition(roll=math.radians(3.0))
    rig.release()
    report = rig.wait_report()
    assert report.passed, report.summary
    times = {event.gear_id: event.extension_time for event in report.events}
    assert times["left_main_gear"] > times["right_main_gear"]  # right wing down: the left gear climbs at the end


def test_my_eicas_logic_sees_gear_disagree_for_a_failed_sensor(rig_factory):
    rig = rig_factory("fast", monitor_params={"disagree_time": 1.0})
    rig.inject_fault("nose_gear", "DOWNLOCK_SENSOR_FAIL")
    rig.release(at=rig.sim_time + 0.5)
    rig.wait_phase("nose_gear", "DOWNLOCKED")
    rig.wait_sim_time(rig.sim_time + 1.5)
    assert "GEAR DISAGREE" in rig.indication_messages()
    assert rig.indication().lights[0] == 1  # red: the crew cannot see the nose gear locked
