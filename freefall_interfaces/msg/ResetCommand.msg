# Reset at the header's stamp: every gear back to up-locked, faults cleared, the nominal flight condition, as the
# /freefall_sim/reset service does, but at a time of its own, as every command (a stamp of zero or past: at the
# next tick). Commands stamped for after it still apply. A stepping that stopped on an error is started again by
# the service only.
std_msgs/Header header
