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
# Fraction of the last batch's episodes that landed (a hovering policy earns a mean return
# near a landing one's, but lands nothing).
float64 landed_fraction
# The learning rate of the last update, the largest importance weight in it, the mean KL
# divergence it moved the policy by, and the gradient steps it took.
float64 learning_rate
float64 max_weight
float64 kl
uint32 epochs
# The policy's mean entropy over the last batch's states before the update, and the weight
# of the entropy bonus in that update (0 once --entropy-until has passed).
float64 entropy
float64 entropy_coef
# The greedy evaluation on the validation seeds made after the last update: how many
# episodes (0: none was made, and the two values below are NaN), their mean return and the
# fraction that landed.
uint32 eval_episodes
float64 eval_mean_return
float64 eval_landed_fraction
# That fraction's 95% confidence interval (Wilson's score interval; NaN with no evaluation):
# what eval_episodes episodes can tell.
float64 eval_landed_low
float64 eval_landed_high
# Mean return of the best greedy evaluation so far (the policy saved as NAME-best; NaN
# before the first).
float64 best_eval_mean_return
# The best greedy evaluation's landed fraction (NaN before the first), and the env steps at
# which the best evaluation first met the landing bar (mean >= 200 and >= 90% landed; 0:
# not yet). Past --total-steps, training goes on while it has not, up to --max-steps.
float64 best_eval_landed_fraction
uint64 landed_at_steps
