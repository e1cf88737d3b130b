# A full pose for the robot: one value per axis, axis 1 first.
std_msgs/Header header
uint8[] values
# Seconds to reach the pose (0 = the robot file's default move duration);
# never faster than the robot file's speed limits allow.
float32 duration
# Who sent it (e.g. "optimizer", "cli"): shows in logs and errors.
string source
# The lease from /borfeo/lease while a run holds the face (else empty).
string lease
