name: uplock-jam-cleared-by-reset
description: The nose uplock jams, the first extension fails (GEAR NOT DOWN); a reset clears the fault and the second extension passes. Each extension is judged on its own.
timeline:
  - {at: 0.2, fault: {gear: nose_gear, type: UPLOCK_JAM}}
  - {at: 0.5, release: all}
  - {at: 14.0, reset: true}
  - {at: 15.0, release: all}
expect:
  reports: 2
  extensions:
    - passed: false
      gears:
        nose_gear: {locked: false}
        left_main_gear: {locked: true, time: [8.55, 8.75]}
    - passed: true
      gears:
        nose_gear: {locked: true, time: [6.75, 6.95]}
        left_main_gear: {locked: true, time: [8.55, 8.75]}
  indication: {must: [GEAR NOT DOWN]}
