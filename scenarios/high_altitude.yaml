name: high-altitude
description: 10,000 m pressure altitude at the same true airspeed; thinner air, less nose-gear drag.
flight_condition: {pressure_altitude: 10000.0}
timeline:
  - {at: 0.5, release: all}
expect:
  passed: true
  gears:
    nose_gear: {locked: true, time: [7.55, 7.8]}
    right_main_gear: {time: [8.55, 8.75]}
