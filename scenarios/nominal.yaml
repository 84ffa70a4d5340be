name: nominal
description: Nominal emergency extension (90 m/s, 5,000 ft, 4 deg pitch, wings level, 1 g, fluid 20 C).
timeline:
  - {at: 0.5, release: all}
expect:
  passed: true
  reports: 1
  gears:
    nose_gear: {locked: true, time: [6.75, 6.95], energy: [30, 35]}
    left_main_gear: {locked: true, time: [8.55, 8.75], energy: [7, 9]}
    right_main_gear: {locked: true, time: [8.55, 8.75], energy: [7, 9]}
  indication: {must_not: [GEAR DISAGREE, GEAR NOT DOWN]}
