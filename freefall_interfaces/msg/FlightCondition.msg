# Flight condition acting on the gears (command on /freefall/cmd/flight_condition, and the one in
# force inside RigState). SI units and radians, REP 103 axes.
std_msgs/Header header
float64 true_airspeed       # m/s, >= 0
float64 pressure_altitude   # m, ISA pressure altitude
float64 roll                # rad, right wing down positive
float64 pitch               # rad, nose up positive
float64 angle_of_attack     # rad
float64 normal_load_factor 1.0  # g (dimensionless), 1.0 = level flight (the default)
