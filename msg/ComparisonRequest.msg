# The pair of faces that awaits people's choice (objective preference or
# preference_blend), latched on borfeo/comparison_request by optimizer_node
# whenever it changes.
bool awaiting
# The new trial and the earlier trial it is compared with (valid when awaiting),
# and the emotion asked about ("which looks more <emotion>?").
uint32 trial
uint32 other
string emotion
# The two photos the raters judge, as paths under the run directory (the
# console serves them as /api/trials/<i>/image).
string trial_image
string other_image
uint32 min_raters
# Who has answered this pair so far.
string[] raters
float32 waiting_seconds
# Seconds the pair waits for min_raters in all (0: as long as it takes).
float32 timeout_seconds
# The last closed trial (-1: none yet) and how it closed: compared | timed out | cancelled.
int32 last_trial
string last_outcome
