# Verdict of one emergency extension, published once all released gears are locked or timed out.
std_msgs/Header header
LockEvent[] events
string<=32[] failed_gear_ids
bool passed
string summary
