# Hydraulic state of one gear actuator (inside HydraulicState).
string<=32 gear_id
float64 extend_chamber_pressure   # Pa absolute
float64 retract_chamber_pressure  # Pa absolute
float64 extend_line_flow          # m^3/s, positive into the actuator
float64 retract_line_flow         # m^3/s, positive into the actuator
bool cavitating                   # a chamber is held at the vapour/air-release pressure floor
