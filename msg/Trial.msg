# One trial of a run, as it was written to trials.jsonl.
# header.stamp: when the trial was written.
std_msgs/Header header
uint32 index
uint32 n_trials
string emotion
# The run's directory (absolute) and the trial's scored frame relative to it, as
# trials.jsonl's "image" has it ("" when no frame was saved): with them a console
# or a bag finds the trial's record and image without guessing which run wrote it.
string run_dir
string image
# seed (a named pose tried first) / initial (space-filling) / model (chosen by the
# GP) / confirm (one of the best candidates filmed again at the end of the run)
string phase
# ok / failed; a failed trial's cause: pose (hid the face) | setup (camera,
# scorer) | robot (the face did not do what it was told) | rating (too few people
# rated it before rating_timeout: its scores are the machine's)
string status
string failure_cause
string failure
float32[] params
uint8[] values
# The positions measured when the trial was scored (empty: open loop or failed).
uint8[] measured
EmotionScores scores
# Where the trial's time went (s): waiting for camera frames, scoring them, the whole trial.
float32 capture_seconds
float32 inference_seconds
float32 trial_seconds
float32 objective
float32 best_objective
uint32 best_index
