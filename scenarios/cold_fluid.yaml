name: cold-fluid
description: Reservoir fluid at -10 C; thicker fluid slows every gear.
parameters: {fluid.temperature: -10.0}
timeline:
  - {at: 0.5, release: all}
expect:
  passed: true
  gears:
    nose_gear: {locked: true, time: [7.5, 7.7]}
    left_main_gear: {locked: true, time: [9.05, 9.3]}
