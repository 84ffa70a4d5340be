# Cockpit-style gear indication, driven by the gear sensors (not the true angles).
uint8 OFF=0
uint8 RED=1
uint8 GREEN=2

std_msgs/Header header
uint8[] lights              # one per gear, in gear order: OFF up-locked, RED in transit/disagree, GREEN down-locked
string[] messages           # e.g. GEAR DISAGREE, GEAR NOT DOWN
