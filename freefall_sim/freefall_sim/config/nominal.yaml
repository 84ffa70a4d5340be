# Nominal rig: a regional-jet-class aircraft (E-Jet-like, ~39 t) in a gravity (free-fall) gear extension.
#
# The one definition of every model parameter. Each leaf: value (SI; angles in rad, temperatures in degC),
# unit, range [min, max] (what the model accepts), source: [SRC] a published fact, [EST] an engineering
# estimate with its reasoning, [CAL] calibrated so the nominal extension gives the paper's results
# (nose gear 6.86 s, main gears 8.65 s; see docs/model.md for the calibration).
# A user parameter file has this layout and may give only some keys, as bare values or full leaves.
# `freefall simulate --set GROUP.NAME=VALUE` and the sim node's ROS parameters address the same keys.

environment:
  gravity: {value: 9.80665, unit: m/s^2, range: [9.7, 9.9], source: "[SRC] standard gravity (ISO 80000-3)"}

# The flight condition of the nominal extension (the sim node's initial condition; simulate's defaults).
# Units and allowed ranges are the flight-condition fields' own (freefall_common.flight).
nominal_flight_condition:
  true_airspeed: {value: 90.0, source: "[EST] ~175 kt, a gear-extension speed below V_LO (~250 kt)"}
  pressure_altitude: {value: 1524.0, source: "[EST] 5,000 ft, an approach altitude"}
  roll: {value: 0.0, source: "[EST] wings level"}
  pitch: {value: 0.0698, source: "[EST] 4 deg nose up, level flight at approach speed"}
  angle_of_attack: {value: 0.0698, source: "[EST] 4 deg, equal to pitch in level flight"}
  normal_load_factor: {value: 1.0, source: "[EST] 1 g level flight"}

fluid:
  name: {value: Skydrol LD-4, choices: [Skydrol LD-4, MIL-PRF-5606], source: "[SRC] label of the fluid whose laws follow: transport jets' hydraulics use phosphate-ester fluid (Skydrol, Hyjet); config/mil_prf_5606.yaml switches all of them to the mineral-oil fluid of smaller aircraft"}
  temperature: {value: 20.0, unit: degC, range: [-40.0, 70.0], source: "[EST] reservoir temperature of the nominal case; the viscosity laws are valid -40..+70 C"}
  viscosity_walther_a: {value: 7.5515, unit: "1", range: [5.0, 10.0], source: "[SRC] Walther-law fit for Skydrol LD-4 used by Simscape's stock fluids (log log (nu_cSt + C) = A - B log T_K)"}
  viscosity_walther_b: {value: 3.0178, unit: "1", range: [1.0, 5.0], source: "[SRC] as above"}
  viscosity_walther_c: {value: 2.561e-7, unit: m^2/s, range: [0.0, 1.0e-6], source: "[SRC] as above, C = 0.2561 cSt"}
  density_reference: {value: 990.0, unit: kg/m^3, range: [700.0, 1200.0], source: "[SRC] Skydrol LD-4 at 24 C"}
  density_reference_temperature: {value: 24.0, unit: degC, range: [-40.0, 70.0], source: "[SRC] as above"}
  density_temperature_slope: {value: -0.7813, unit: kg/(m^3 K), range: [-2.0, 0.0], source: "[SRC] as above"}
  bulk_modulus: {value: 1.9e9, unit: Pa, range: [5.0e8, 3.0e9], source: "[EST] phosphate esters sit between MIL-PRF-5606 (1.79 GPa) and Skydrol 500B-4 (2.34 GPa)"}
  cavitation_pressure: {value: 2000.0, unit: Pa, range: [0.0, 50000.0], source: "[EST] vapour/air-release floor of a volume drained below ambient: a few kPa abs"}
  pressure_floor: {value: cavitation, choices: [cavitation, none], source: "[EST] cavitation: no pressure falls below cavitation_pressure (a drained volume fills with vapour and air); none: the paper's Eqs 15-16 taken literally, pressure linear in the stored volume and free to go below zero (shows what the floor changes)"}

reservoir:
  pressure: {value: 4.5e5, unit: Pa, range: [5.0e4, 2.0e6], source: "[SRC] regulated reservoir pressurisation ~4.5 bar abs (A330 class)"}

tubing:
  youngs_modulus: {value: 1.93e11, unit: Pa, range: [5.0e10, 2.5e11], source: "[SRC] CRES 21-6-9 / 304 1/8 hard tubing, E ~193 GPa"}
  poisson_ratio: {value: 0.29, unit: "1", range: [0.2, 0.45], source: "[SRC] CRES, nu 0.29"}

free_fall_valve:
  port_diameter: {value: 2.194e-3, unit: m, range: [1.0e-3, 20.0e-3], source: "[CAL] each line's damping orifice in the free-fall valve (sharp-edged, Cd 0.6), where most of the extension's damping is taken: sized so the nominal nose extension takes 6.86 s (docs/model.md, calibration)"}
  internal_volume: {value: 5.0e-5, unit: m^3, range: [1.0e-6, 1.0e-3], source: "[EST] valve body and return manifold galleries, 50 cm^3"}
  check_cracking_pressure: {value: 0.2e5, unit: Pa, range: [0.0, 5.0e6], source: "[EST] 0.2 bar, a poppet check valve's cracking pressure (restrictor check valves and refill valves)"}
  check_full_open_pressure: {value: 1.0e5, unit: Pa, range: [1.0, 1.0e7], source: "[EST] 1 bar: fully open a little above cracking"}

return_line:
  length: {value: 3.0, unit: m, range: [0.1, 30.0], source: "[EST] free-fall valve (main-gear bay) to the reservoir"}
  inner_diameter: {value: 14.1e-3, unit: m, range: [2.0e-3, 50.0e-3], source: "[SRC] 5/8 in x 0.035 in CRES tube"}
  wall_thickness: {value: 0.889e-3, unit: m, range: [0.2e-3, 5.0e-3], source: "[SRC] 0.035 in"}

nose_gear:
  mass: {value: 220.0, unit: kg, range: [10.0, 5000.0], source: "[EST] swinging mass; Torenbeek ~260 kg incl. non-swinging parts for a 39 t aircraft"}
  cg_distance: {value: 0.9, unit: m, range: [0.05, 5.0], source: "[EST] pivot to CG"}
  moment_of_inertia: {value: 220.0, unit: kg m^2, range: [1.0, 20000.0], source: "[EST] about the pivot (m a^2 = 178 plus distribution)"}
  length: {value: 1.4, unit: m, range: [0.2, 6.0], source: "[EST] pivot to wheel axle"}
  viscous_friction: {value: 60.0, unit: N m s/rad, range: [0.0, 1.0e5], source: "[EST] bearings, door linkage: ~1% of the weight torque at 0.3 rad/s"}
  coulomb_friction: {value: 20.0, unit: N m, range: [0.0, 5000.0], source: "[EST] dry friction of pivot bearings, actuator seals and the door linkage, ~1% of the largest weight torque (1.9 kN m); smooth sign, full above ~0.6 deg/s"}
  lock_spring_torque: {value: 0.0, unit: N m, range: [0.0, 5000.0], source: "[EST] the nose gear's lock is driven home by weight at +4 deg pitch and by drag; its lock springs are not modelled"}
  lock_spring_engage_angle: {value: 1.4835, unit: rad, range: [1.0, 1.55], source: "[EST] 85 deg (unused while the torque is 0)"}
  actuator_bore: {value: 70.0e-3, unit: m, range: [10.0e-3, 300.0e-3], source: "[EST] sized, not fitted: retraction torque at 207 bar twice the largest the gear needs (weight at 1 g plus drag at 250 kt, sea level) at every angle: 69.3 mm, rounded up (docs/model.md, actuator sizing)"}
  actuator_rod_diameter: {value: 30.0e-3, unit: m, range: [5.0e-3, 250.0e-3], source: "[EST] rod for a ~0.3 m stroke in compression"}
  actuator_dead_volume: {value: 2.0e-5, unit: m^3, range: [1.0e-7, 1.0e-3], source: "[EST] each chamber at end of stroke: port, end cap, hose to the restrictor"}
  actuator_barrel_wall_thickness: {value: 4.0e-3, unit: m, range: [0.5e-3, 30.0e-3], source: "[EST] steel barrel (same E, nu as tubing)"}
  actuator_internal_leakage: {value: 2.0e-14, unit: m^3/(s Pa), range: [0.0, 1.0e-9], source: "[EST] new piston seal: ~1 ml/min at 10 bar"}
  actuator_external_leakage: {value: 1.0e-15, unit: m^3/(s Pa), range: [0.0, 1.0e-9], source: "[EST] new rod seal: a drop per minute"}
  actuator_gear_attachment_radius: {value: 0.25, unit: m, range: [0.02, 3.0], source: "[EST] rod end on the gear, from the pivot"}
  actuator_gear_attachment_angle: {value: 0.0, unit: rad, range: [-3.1416, 3.1416], source: "[EST] on the gear axis"}
  actuator_structure_x: {value: 0.4, unit: m, range: [-5.0, 5.0], source: "[EST] barrel end on the structure, along the stowed gear; with the above: 0.62 -> 0.94 m long, 0.32 m stroke, arm 0.24 m falling to 0.11 m at the lock (the damping fades near the lock, so the nose gear arrives faster than the mains)"}
  actuator_structure_y: {value: 0.6, unit: m, range: [-5.0, 5.0], source: "[EST] barrel end, above the stowed gear: the actuator lengthens as the gear extends (Eq. 22)"}
  extend_line_length: {value: 7.0, unit: m, range: [0.1, 50.0], source: "[EST] nose bay to the free-fall valve"}
  extend_line_inner_diameter: {value: 8.255e-3, unit: m, range: [2.0e-3, 50.0e-3], source: "[SRC] 3/8 in x 0.025 in CRES tube"}
  extend_line_wall_thickness: {value: 0.635e-3, unit: m, range: [0.2e-3, 5.0e-3], source: "[SRC] 0.025 in"}
  retract_line_length: {value: 7.0, unit: m, range: [0.1, 50.0], source: "[EST] as the extend line"}
  retract_line_inner_diameter: {value: 8.255e-3, unit: m, range: [2.0e-3, 50.0e-3], source: "[SRC] 3/8 in x 0.025 in CRES tube"}
  retract_line_wall_thickness: {value: 0.635e-3, unit: m, range: [0.2e-3, 5.0e-3], source: "[SRC] 0.025 in"}
  restrictor_extend_diameter: {value: 3.2e-3, unit: m, range: [0.3e-3, 20.0e-3], source: "[SRC] trim restrictor 1, the paper's initial design (Table 1)"}
  restrictor_extend_discharge: {value: sharp_edged, choices: [sharp_edged, length_dependent], source: "[EST] thin-plate restrictor: Cd 0.6 (paper)"}
  restrictor_extend_length: {value: 1.0e-3, unit: m, range: [1.0e-4, 0.1], source: "[EST] used only if length_dependent"}
  restrictor_extend_topology: {value: bypass, choices: [series, bypass, one_way, snubber], source: "[EST] restrictor block: a fixed main orifice with a trim restrictor in parallel, the trim setting the damping finely (and a blocked trim cannot stop the extension); the trim restrictor is the paper's restrictor 1 (series: the restrictor alone; one_way: a check valve in parallel; snubber: the main port in parallel, covered near the lock; docs/model.md, valves)"}
  restrictor_extend_parallel_diameter: {value: 3.237e-3, unit: m, range: [0.1e-3, 20.0e-3], source: "[CAL] the block's fixed main orifice, so that the paper's optimum (both trim restrictors 3.2 -> 0.55 mm) lowers the lock energy by the paper's 11.7% (docs/model.md, calibration)"}
  restrictor_extend_free_direction: {value: into_actuator, choices: [into_actuator, out_of_actuator], source: "[EST] one_way only: the direction its check valve passes freely"}
  restrictor_extend_snubber_angle: {value: 1.3963, unit: rad, range: [0.0, 1.55], source: "[EST] snubber only: 80 deg, where the spear starts covering the main port (closed 3 deg later)"}
  restrictor_retract_diameter: {value: 3.2e-3, unit: m, range: [0.3e-3, 20.0e-3], source: "[SRC] trim restrictor 2, the paper's initial design (Table 1)"}
  restrictor_retract_discharge: {value: length_dependent, choices: [sharp_edged, length_dependent], source: "[EST] drilled plug restrictor: Cd from Eqs 12-14"}
  restrictor_retract_length: {value: 6.0e-3, unit: m, range: [1.0e-4, 0.1], source: "[EST] plug length"}
  restrictor_retract_topology: {value: bypass, choices: [series, bypass, one_way, snubber], source: "[EST] restrictor block: a fixed main orifice with a trim restrictor in parallel, the trim setting the damping finely (and a blocked trim cannot stop the extension); the trim restrictor is the paper's restrictor 2 (series: the restrictor alone; one_way: a check valve in parallel; snubber: the main port in parallel, covered near the lock; docs/model.md, valves)"}
  restrictor_retract_parallel_diameter: {value: 3.237e-3, unit: m, range: [0.1e-3, 20.0e-3], source: "[CAL] the block's fixed main orifice, so that the paper's optimum (both trim restrictors 3.2 -> 0.55 mm) lowers the lock energy by the paper's 11.7% (docs/model.md, calibration)"}
  restrictor_retract_free_direction: {value: into_actuator, choices: [into_actuator, out_of_actuator], source: "[EST] one_way only: the direction its check valve passes freely"}
  restrictor_retract_snubber_angle: {value: 1.3963, unit: rad, range: [0.0, 1.55], source: "[EST] snubber only: 80 deg, where the spear starts covering the main port (closed 3 deg later)"}
  refill_valve_diameter: {value: 0.0, unit: m, range: [0.0, 20.0e-3], source: "[EST] check valve from the return manifold into the extend chamber (anti-cavitation); 0: none, the paper's circuit"}
  drag_wheel_count: {value: 2.0, unit: "1", range: [1.0, 4.0], integer: true, source: "[SRC] twin nose wheels"}
  drag_wheel_diameter: {value: 0.61, unit: m, range: [0.1, 2.0], source: "[SRC] 24x7.7-10 nose tyre"}
  drag_wheel_width: {value: 0.196, unit: m, range: [0.02, 1.0], source: "[SRC] as above"}
  drag_wheel_coefficient: {value: 0.25, unit: "1", range: [0.0, 2.0], source: "[EST] tyre C_D 0.25-0.30 on diameter x width (ESDU 79015 charts not available)"}
  drag_cylinder_length: {value: 0.6, unit: m, range: [0.0, 5.0], source: "[EST] exposed shock strut"}
  drag_cylinder_diameter: {value: 0.12, unit: m, range: [0.01, 1.0], source: "[EST] strut diameter"}
  drag_cylinder_coefficient: {value: 1.2, unit: "1", range: [0.0, 3.0], source: "[SRC] circular cylinder, subcritical Re"}
  drag_rectangle_length: {value: 0.35, unit: m, range: [0.0, 5.0], source: "[EST] torque links / drag brace"}
  drag_rectangle_width: {value: 0.2, unit: m, range: [0.01, 2.0], source: "[EST] as above"}
  drag_rectangle_coefficient: {value: 2.0, unit: "1", range: [0.0, 3.0], source: "[SRC] sharp-edged rectangular section face-on"}
  drag_exposure_start_angle: {value: 0.2094, unit: rad, range: [0.0, 1.5], source: "[EST] 12 deg: wheels reach the fuselage boundary"}
  drag_wheels_out_angle: {value: 0.6109, unit: rad, range: [0.01, 1.55], source: "[EST] 35 deg: wheels clear of the bay"}

# Both main gears have the same parameters (paper, Section 3): one block, shared through a YAML anchor.
left_main_gear: &main_gear
  mass: {value: 600.0, unit: kg, range: [10.0, 5000.0], source: "[EST] swinging mass; Torenbeek ~640 kg"}
  cg_distance: {value: 1.3, unit: m, range: [0.05, 5.0], source: "[EST] pivot to CG"}
  moment_of_inertia: {value: 1200.0, unit: kg m^2, range: [1.0, 20000.0], source: "[EST] about the pivot (m a^2 = 1014 plus distribution)"}
  length: {value: 2.0, unit: m, range: [0.2, 6.0], source: "[EST] pivot to wheel axle"}
  viscous_friction: {value: 200.0, unit: N m s/rad, range: [0.0, 1.0e5], source: "[EST] bearings, side-brace and door linkage"}
  coulomb_friction: {value: 80.0, unit: N m, range: [0.0, 5000.0], source: "[EST] pivot bearings, side-brace joints, seals and door linkage, ~1% of the largest weight torque (7.6 kN m)"}
  lock_spring_torque: {value: 1000.0, unit: N m, range: [0.0, 5000.0], source: "[EST] side-stay lock springs pulling the lock links over centre, as gear torque (not in the paper): ~160 J over the last 9 deg carry the upper wing's gear through its uphill last degrees up to ~6 deg of roll"}
  lock_spring_engage_angle: {value: 1.3963, unit: rad, range: [1.0, 1.55], source: "[EST] 80 deg: the lock links reach the springs' effective range"}
  actuator_bore: {value: 73.0e-3, unit: m, range: [10.0e-3, 300.0e-3], source: "[EST] sized as the nose actuator: 2x the weight torque at 1 g at every angle at 207 bar: 73.0 mm (docs/model.md, actuator sizing)"}
  actuator_rod_diameter: {value: 30.0e-3, unit: m, range: [5.0e-3, 250.0e-3], source: "[EST] the main actuator shortens as the gear extends, so P_R on the rod area resists the fall: P_R A_rod |r| (~60 N m) must stay below the weight torque at the lock, m g a cos 89 deg (~130 N m), or the gear stalls short of the lock"}
  actuator_dead_volume: {value: 3.0e-5, unit: m^3, range: [1.0e-7, 1.0e-3], source: "[EST] each chamber at end of stroke"}
  actuator_barrel_wall_thickness: {value: 6.0e-3, unit: m, range: [0.5e-3, 30.0e-3], source: "[EST] steel barrel"}
  actuator_internal_leakage: {value: 2.0e-14, unit: m^3/(s Pa), range: [0.0, 1.0e-9], source: "[EST] new piston seal"}
  actuator_external_leakage: {value: 1.0e-15, unit: m^3/(s Pa), range: [0.0, 1.0e-9], source: "[EST] new rod seal"}
  actuator_gear_attachment_radius: {value: 0.25, unit: m, range: [0.02, 3.0], source: "[EST] rod end on the gear, from the pivot"}
  actuator_gear_attachment_angle: {value: 0.0, unit: rad, range: [-3.1416, 3.1416], source: "[EST] on the gear axis"}
  actuator_structure_x: {value: -0.55, unit: m, range: [-5.0, 5.0], source: "[EST] barrel end on the structure, outboard of the pivot; with the above: 1.13 -> 0.78 m long, 0.35 m stroke, arm 0.18-0.25 m"}
  actuator_structure_y: {value: -0.8, unit: m, range: [-5.0, 5.0], source: "[EST] barrel end, below the stowed gear: the actuator shortens as the gear extends (Eq. 23)"}
  extend_line_length: {value: 10.0, unit: m, range: [0.1, 50.0], source: "[EST] main bay to the free-fall valve, routed"}
  extend_line_inner_diameter: {value: 10.92e-3, unit: m, range: [2.0e-3, 50.0e-3], source: "[SRC] 1/2 in x 0.035 in CRES tube"}
  extend_line_wall_thickness: {value: 0.889e-3, unit: m, range: [0.2e-3, 5.0e-3], source: "[SRC] 0.035 in"}
  retract_line_length: {value: 10.0, unit: m, range: [0.1, 50.0], source: "[EST] as the extend line"}
  retract_line_inner_diameter: {value: 10.92e-3, unit: m, range: [2.0e-3, 50.0e-3], source: "[SRC] 1/2 in x 0.035 in CRES tube"}
  retract_line_wall_thickness: {value: 0.889e-3, unit: m, range: [0.2e-3, 5.0e-3], source: "[SRC] 0.035 in"}
  restrictor_extend_diameter: {value: 6.0e-3, unit: m, range: [0.3e-3, 20.0e-3], source: "[EST] restrictor 1, open: the extend chamber is fed through it from the manifold (it cavitates behind the valve port all the same, docs/model.md)"}
  restrictor_extend_discharge: {value: sharp_edged, choices: [sharp_edged, length_dependent], source: "[EST] thin-plate restrictor"}
  restrictor_extend_length: {value: 1.0e-3, unit: m, range: [1.0e-4, 0.1], source: "[EST] used only if length_dependent"}
  restrictor_extend_topology: {value: series, choices: [series, bypass, one_way, snubber], source: "[EST] the restrictor alone carries the line flow (the paper's circuit); bypass: a fixed orifice in parallel; one_way: a check valve in parallel; snubber: the main port in parallel, covered near the lock (docs/model.md, valves)"}
  restrictor_extend_parallel_diameter: {value: 5.0e-3, unit: m, range: [0.1e-3, 20.0e-3], source: "[EST] bypass orifice, check-valve seat or snubber port (unused with series)"}
  restrictor_extend_free_direction: {value: into_actuator, choices: [into_actuator, out_of_actuator], source: "[EST] one_way only: the direction its check valve passes freely"}
  restrictor_extend_snubber_angle: {value: 1.3963, unit: rad, range: [0.0, 1.55], source: "[EST] snubber only: 80 deg, where the spear starts covering the main port (closed 3 deg later)"}
  restrictor_retract_diameter: {value: 2.739e-3, unit: m, range: [0.3e-3, 20.0e-3], source: "[CAL] restrictor 2, the main gears' extension damper (the paper gives only the nose gear's restrictors): sized so the nominal extension takes 8.65 s (docs/model.md, calibration)"}
  restrictor_retract_discharge: {value: length_dependent, choices: [sharp_edged, length_dependent], source: "[EST] drilled plug restrictor"}
  restrictor_retract_length: {value: 6.0e-3, unit: m, range: [1.0e-4, 0.1], source: "[EST] plug length"}
  restrictor_retract_topology: {value: series, choices: [series, bypass, one_way, snubber], source: "[EST] the restrictor alone carries the line flow (the paper's circuit); bypass: a fixed orifice in parallel; one_way: a check valve in parallel; snubber: the main port in parallel, covered near the lock (docs/model.md, valves)"}
  restrictor_retract_parallel_diameter: {value: 5.0e-3, unit: m, range: [0.1e-3, 20.0e-3], source: "[EST] bypass orifice, check-valve seat or snubber port (unused with series)"}
  restrictor_retract_free_direction: {value: into_actuator, choices: [into_actuator, out_of_actuator], source: "[EST] one_way only: the direction its check valve passes freely"}
  restrictor_retract_snubber_angle: {value: 1.3963, unit: rad, range: [0.0, 1.55], source: "[EST] snubber only: 80 deg, where the spear starts covering the main port (closed 3 deg later)"}
  refill_valve_diameter: {value: 0.0, unit: m, range: [0.0, 20.0e-3], source: "[EST] check valve from the return manifold into the extend chamber (anti-cavitation); 0: none, the paper's circuit"}

right_main_gear: *main_gear
