# One gear's extension result, published by freefall_monitor at its down-lock or at its timeout.
std_msgs/Header header
string<=32 gear_id
builtin_interfaces/Time release_time
builtin_interfaces/Time lock_time       # zero when the gear timed out without locking
float64 extension_time                  # s, release to down-lock (time waited when timed out)
float64 kinetic_energy_at_lock          # J, just before down-lock
float64 peak_angular_velocity           # rad/s during the extension
float64 peak_pressure                   # Pa absolute, highest chamber pressure during the extension
bool time_ok                            # locked within max_extension_time
bool energy_ok                          # lock_energy_min <= kinetic_energy_at_lock <= lock_energy_max
string detail                           # reason in words
