name: partial-release-then-the-rest
description: The nose gear is released alone and locks; the main gears are released after its report, with no reset, and make an extension (and a report) of their own.
timeline:
  - {at: 0.5, release: [nose_gear]}
  - {at: 10.0, release: [left_main_gear, right_main_gear]}
expect:
  reports: 2
  extensions:
    - gears:
        nose_gear: {locked: true, time: [6.75, 6.95]}
    - gears:
        left_main_gear: {locked: true, time: [8.55, 8.75]}
        right_main_gear: {locked: true, time: [8.55, 8.75]}
