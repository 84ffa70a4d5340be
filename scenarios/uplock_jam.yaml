name: uplock-jam
description: The nose gear's uplock is jammed; the crew sees GEAR NOT DOWN and the monitor fails the nose gear.
timeline:
  - {at: 0.2, fault: {gear: nose_gear, type: UPLOCK_JAM}}
  - {at: 0.5, release: all}
expect:
  passed: false
  gears:
    nose_gear: {locked: false}
    left_main_gear: {locked: true, time: [8.55, 8.75]}
  indication: {must: [GEAR NOT DOWN]}
