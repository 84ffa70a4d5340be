name: clogged-restrictor
description: >-
  Contamination leaves the nose actuator's restrictor blocks a tenth of their area; the nose gear needs
  ~15.7 s, so at its 12 s limit the monitor fails it and the crew sees GEAR NOT DOWN. The mains are not
  affected.
timeline:
  - {at: 0.2, fault: {gear: nose_gear, type: RESTRICTOR_CLOG, magnitude: 0.1}}
  - {at: 0.5, release: all}
expect:
  passed: false
  gears:
    nose_gear: {locked: false}
    left_main_gear: {locked: true, time: [8.55, 8.8]}
  indication: {must: [GEAR NOT DOWN]}
