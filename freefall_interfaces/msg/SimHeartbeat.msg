# freefall_sim's liveness at 10 Hz of wall time, whatever its mode: a lockstep sim waiting for a step, or a
# fast sim waiting for the monitor, publishes no state but is alive and says so here.
uint8 TICKING=0
uint8 WAITING_FOR_STEP=1     # lockstep: ticks only when /freefall_sim/step asks
uint8 WAITING_FOR_MONITOR=2  # waits for freefall_monitor to subscribe (wait_for_monitor), or, fast, to catch up
uint8 FAILED=3               # the stepping stopped on an error (detail); /freefall_sim/reset starts it again
uint8 HELD=4                 # held on /freefall_sim/hold until resumed

std_msgs/Header header       # stamp: the sim's time now
string session_id            # as RigState.session_id
uint8 activity               # one of the constants above
string detail                # the error when FAILED, else what it waits for (or empty)
