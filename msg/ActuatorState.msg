std_msgs/Header header
# The pose the bridge is moving to (or holds).
uint8[] target
# Potentiometer readings from the controller (empty when stale or absent).
uint8[] measured
bool moving
# moving | settling (sent, not yet measured there) | arrived | drifted (left the
# pose after arriving) | not_reached (arrival_timeout passed) | interrupted (stopped
# by the bridge: a fault, lost feedback) | no_feedback | open_loop
string arrival
# Axes (ids) whose reading is not within tolerance of the target, and how far off.
uint8[] off_axes
float32 max_error
# Seconds since the last readings (-1: none yet) and readings per second.
float32 feedback_age
float32 feedback_rate
# Why there is no usable feedback, naming the topic and what was heard ("" when fresh).
string feedback_problem
# Counters a client compares between two looks: any change it did not make
# itself means the trial cannot be trusted.
uint32 move_id
string move_source
uint32 feedback_gaps
uint32 excursions
uint32 faults
# The fault in force ("" when none): moves are refused until /borfeo/clear_fault.
string fault
# Who holds the face (a run's lease), "" when free.
string owner
# The most recent refusal or error ("" when none; cleared by an accepted command).
string last_error
time last_error_stamp
uint32 refused
# Largest |measured - predicted| over the axes (units), where predicted is what the
# commissioned plant (or the robot file's lag bound) says the face should read now.
float32 following_error
# The same error as a share of the band the lag model allows on that axis (its margin plus a
# share of the predicted lag): over 1 is a reading beyond the band, three in a row a fault.
float32 following_share
# The commissioning the bridge measures with: its file and date ("" when none is loaded:
# readings are taken in command units), and its age in days (-1: none).
string commissioning
float32 commissioning_age_days
# True while the operator's emergency stop holds the face at neutral (a fault, latched
# until /borfeo/clear_fault).
bool emergency_stop
