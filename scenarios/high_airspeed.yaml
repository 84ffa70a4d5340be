name: high-airspeed
description: 130 m/s (~250 kt, about V_LO); drag drives the backward-extending nose gear hard into its lock.
flight_condition: {true_airspeed: 130.0}
timeline:
  - {at: 0.5, release: all}
expect:
  passed: true
  gears:
    nose_gear: {locked: true, time: [6.0, 6.2], energy: [60, 75]}
    left_main_gear: {time: [8.55, 8.75]}
