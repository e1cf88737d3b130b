std_msgs/Header header
# The pose the bridge is moving to (or holds).
uint8[] target
# Potentiometer readings from the controller (empty if unknown).
uint8[] measured
bool moving
# The most recent refusal or controller error ("" when none).
string last_error
