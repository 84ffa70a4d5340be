name: roll-right
description: Right wing down 3.4 deg; mirror image of roll-left.
flight_condition: {roll: 0.06}
timeline:
  - {at: 0.5, release: all}
expect:
  passed: true
  gears:
    left_main_gear: {locked: true, time: [9.45, 9.7], energy: [2.5, 4]}
    right_main_gear: {locked: true, time: [7.95, 8.2]}
