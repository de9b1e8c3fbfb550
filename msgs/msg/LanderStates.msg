# The states of several landers of one `lander sim --landers N` process, in one message
# (<namespace>/batch/states): what a learner driving all of them reads instead of N state
# topics. Element i is the state of lander landers[i] (the lander in <namespace>_<index>,
# or <namespace> itself with one lander), with its own episode and step.

uint32[] landers
LanderState[] states
