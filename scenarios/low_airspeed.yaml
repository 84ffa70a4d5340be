name: low-airspeed
description: 60 m/s; less drag help for the nose gear, the mains unchanged.
flight_condition: {true_airspeed: 60.0}
timeline:
  - {at: 0.5, release: all}
expect:
  passed: true
  gears:
    nose_gear: {locked: true, time: [7.45, 7.7]}
    left_main_gear: {time: [8.55, 8.75]}
