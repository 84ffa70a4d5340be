name: roll-left
description: Left wing down 3.4 deg before the handle is pulled; the right main gear climbs its last degrees.
flight_condition: {roll: -0.06}
timeline:
  - {at: 0.5, release: all}
expect:
  passed: true
  gears:
    nose_gear: {time: [6.75, 6.95]}
    left_main_gear: {locked: true, time: [7.95, 8.2]}
    right_main_gear: {locked: true, time: [9.45, 9.7], energy: [2.5, 4]}
