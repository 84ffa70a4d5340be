name: roll-left
description: Left wing down 4.6 deg before the handle is pulled; the right main gear climbs its last degrees.
flight_condition: {roll: -0.08}
timeline:
  - {at: 0.5, release: all}
expect:
  passed: true
  gears:
    nose_gear: {time: [6.75, 6.95]}
    left_main_gear: {locked: true, time: [7.7, 7.95]}
    right_main_gear: {locked: true, time: [9.6, 9.85], energy: [3, 5]}
