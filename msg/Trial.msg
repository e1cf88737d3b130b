uint32 index
string emotion
# seed / initial / model
string phase
float32[] params
uint8[] values
EmotionScores scores
float32 objective
float32 best_objective
uint32 best_index
