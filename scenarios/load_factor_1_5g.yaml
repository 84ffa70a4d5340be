name: load-factor-1.5g
description: 1.5 g pull-up while extending; the gears weigh more and fall faster.
flight_condition: {normal_load_factor: 1.5}
timeline:
  - {at: 0.5, release: all}
expect:
  passed: true
  gears:
    nose_gear: {time: [5.55, 5.75]}
    left_main_gear: {time: [6.85, 7.05]}
