name: partial-release
description: Only the nose gear's uplock is released; the report covers the nose gear alone.
timeline:
  - {at: 0.5, release: [nose_gear]}
expect:
  passed: true
  reports: 1
  gears:
    nose_gear: {locked: true, time: [6.75, 6.95]}
