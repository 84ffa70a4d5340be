name: roll-right
description: Right wing down 4.6 deg; mirror image of roll-left.
flight_condition: {roll: 0.08}
timeline:
  - {at: 0.5, release: all}
expect:
  passed: true
  gears:
    left_main_gear: {locked: true, time: [9.6, 9.85], energy: [3, 5]}
    right_main_gear: {locked: true, time: [7.7, 7.95]}
