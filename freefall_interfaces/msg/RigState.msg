# Complete rig state, published by freefall_sim every tick (same stamp as /joint_states).
std_msgs/Header header
GearState[] gears                 # nose_gear, left_main_gear, right_main_gear
HydraulicState hydraulics
FlightCondition flight_condition  # the condition in force at this tick
uint8[] active_faults             # FaultCommand constants currently active (any gear)
