# How the optimizer's run stands, latched on borfeo/run_state by optimizer_node
# whenever it changes, so a console that connects late, or after the run, knows.
std_msgs/Header header
# idle (no run: the node serves goals) | starting (checks, pre-flight) | running |
# cancelling (asked to stop: the current trial finishes) | writing_report (the run's
# trials are done; best.yaml, the summary and the report are being written) |
# done | cancelled | failed (the last three: the run is over)
string state
# goal (an actionlib goal on borfeo/optimize) | launch (the node's own ~emotion or ~resume)
string source
# The run's emotion; babble for a babble run (mode babble: no emotion, its trials' emotion is empty).
string emotion
uint32 n_trials
uint32 trials_done
string run_dir
# What happened, in words ("" when there is nothing to add).
string message
# The run's result as best.yaml says it (the confirmed pose when the confirm phase ran,
# else the best observed trial); best_index -1: none yet.
int32 best_index
float32 best_objective
# The rule that chose it: confirmed | observed ("" while none).
string best_rule
# The run's HTML report (its index.html; "" when none was written).
string report
