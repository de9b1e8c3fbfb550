# What the sim node has done and refused, published twice a second on <namespace>/sim_status.

builtin_interfaces/Time stamp
uint64 episode
uint32 step
# "lock_step" or "real_time"
string mode
# The action space: true reads ThrustCommand.throttle, false reads ThrustCommand.action.
bool continuous
# Physics steps since the node started.
uint64 steps_total
uint64 commands_applied
# Lock-step: commands repeating the one applied last (its answer was lost, and the commander
# resent it). Not applied again: the states it led to are published again.
uint64 commands_repeated
# Commands refused, by reason. None of them stops the node.
# answers a state older than the current one
uint64 rejected_stale
# answers a state not published yet
uint64 rejected_future
# answers another episode
uint64 rejected_other_episode
# discrete action outside 0..3, or a NaN or infinite throttle
uint64 rejected_invalid_action
# bytes on the command topic that do not decode as a ThrustCommand (truncated, garbage,
# another type under the same name)
uint64 rejected_malformed
# real-time: from another publisher than the episode's commander, which owns the lander
# until it has been silent for command_timeout (lander sim --any-commander: none refused)
uint64 rejected_not_owner
# Elements of <namespace>/batch/thrust, in the whole sim process, that name no lander of it
# or have no partner (landers and commands of different lengths); the same figure in every
# lander's status. Elements for a lander are counted in that lander's own reasons above.
uint64 rejected_batch_element
# Distinct publishers that have sent commands; more than one is logged as a conflict.
uint32 command_publishers
