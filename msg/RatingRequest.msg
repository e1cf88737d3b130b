# The trial that awaits human ratings (objective human or blend), latched on
# borfeo/rating_request by optimizer_node whenever it changes.
bool awaiting
# The trial being rated (valid when awaiting) and its target emotion.
uint32 trial
string emotion
# The emotions the raters are asked about (the target alone, or all seven).
string[] emotions
uint32 min_raters
# Who has rated this trial so far.
string[] raters
float32 waiting_seconds
# The last closed trial (-1: none yet) and how it closed: rated | timed out | cancelled.
int32 last_trial
string last_outcome
# Seconds the trial waits for min_raters in all (0: as long as it takes); what is left
# is timeout_seconds - waiting_seconds at the time of this message.
float32 timeout_seconds
