name: reset-and-second-extension
description: Extend, reset the rig to gear-up, extend again; both extensions pass the same way.
timeline:
  - {at: 0.5, release: all}
  - {at: 12.0, reset: true}
  - {at: 13.0, release: all}
expect:
  passed: true
  reports: 2
  gears:
    nose_gear: {locked: true, time: [6.75, 6.95]}
    right_main_gear: {locked: true, time: [8.55, 8.75]}
