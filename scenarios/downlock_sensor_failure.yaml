name: downlock-sensor-failure
description: The left main gear's downlock proximity sensor fails; the gear locks but the cockpit shows GEAR DISAGREE.
timeline:
  - {at: 0.2, fault: {gear: left_main_gear, type: DOWNLOCK_SENSOR_FAIL}}
  - {at: 0.5, release: all}
expect:
  passed: true
  gears:
    left_main_gear: {locked: true, time: [8.55, 8.75]}
  indication: {must: [GEAR DISAGREE]}
