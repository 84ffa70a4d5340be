name: load-factor-0.5g
description: 0.5 g push-over; the gears weigh half and take far longer, still within the limits.
flight_condition: {normal_load_factor: 0.5}
timeline:
  - {at: 0.5, release: all}
expect:
  passed: true
  gears:
    nose_gear: {locked: true, time: [9.65, 9.95]}
    left_main_gear: {locked: true, time: [13.0, 13.4]}
