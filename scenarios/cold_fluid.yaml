name: cold-fluid
description: Reservoir fluid at -10 C; thicker fluid slows every gear.
parameters: {fluid.temperature: -10.0}
timeline:
  - {at: 0.5, release: all}
expect:
  passed: true
  gears:
    nose_gear: {locked: true, time: [9.75, 10.0]}
    left_main_gear: {locked: true, time: [10.6, 10.9]}
