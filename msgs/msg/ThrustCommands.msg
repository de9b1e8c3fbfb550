# Commands for several landers of one `lander sim --landers N` process, in one message
# (<namespace>/batch/thrust). Element i answers lander landers[i]'s state
# (commands[i].episode, commands[i].step), exactly as that lander's own thrust topic would;
# an element that names no lander, or has no partner (arrays of different lengths), is
# refused alone and counted in every lander's sim_status (rejected_batch_element).

uint32[] landers
ThrustCommand[] commands
