# Progress of `lander learn`, published after every policy update (and while serving).

builtin_interfaces/Time stamp
# "training" or "serving"
string phase
# Environment steps in the episodes learnt from so far.
uint64 env_steps
uint64 updates
uint64 episodes
# Episodes thrown away because the stream broke (a sim node restarted, a state was lost).
uint64 episodes_dropped
# Mean undiscounted return of the last batch (training) or of the episodes served so far.
float64 mean_return
# REINFORCE's surrogate loss of the last update.
float64 loss
# Environment steps per second of wall time, over the last batch.
float64 steps_per_s
