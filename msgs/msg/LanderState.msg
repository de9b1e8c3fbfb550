# The lander after one simulation step, or after a reset (step 0).

# Simulation time of this state (also published on /clock).
builtin_interfaces/Time stamp
# Episode id: 1, 2, ... counted from the start of the sim node.
uint64 episode
# Agent steps taken in this episode; 0 is the state a reset returns.
uint32 step

# Gymnasium LunarLander-v3's observation, unclipped: what an agent sees.
# (pos_x - 10) / 10
float32 x
# (pos_y - 3.9333) / 6.6667
float32 y
# 0.2 * vel_x
float32 vx
# 0.13333 * vel_y
float32 vy
# body angle in rad, unwrapped
float32 angle
# 0.4 * angular velocity
float32 angular_velocity
# 1.0 when legs[0] (the leg on the +x side) touches the ground
float32 leg0_contact
# 1.0 when legs[1] (the leg on the -x side) touches the ground
float32 leg1_contact

# Reward of the step that led here (0 for step 0).
float64 reward
# Crashed, left the screen, or came to rest: the episode is over.
bool terminated
# 1000 steps without termination: the episode is over.
bool truncated
# How the episode ended, on its last state.
uint8 OUTCOME_NONE = 0
uint8 OUTCOME_LANDED = 1
uint8 OUTCOME_CRASHED = 2
uint8 OUTCOME_TRUNCATED = 3
uint8 outcome

# For people watching, in SI units.
# lander body origin in m (x right, y up; the helipad spans x 8..12 at y 3.3)
float64[2] position
# centre-of-mass velocity in m/s
float64[2] velocity
# rad, unwrapped
float64 angle_rad
# rad/s
float64 angular_velocity_rad
# legs[0], legs[1] touch the ground
bool[2] legs_contact

# The thrust applied in the step that led here.
# main engine power: 0 (off) or 0.5..1
float32 main_engine
# side engine power, signed by direction: -1..-0.5 left engine, 0 off, 0.5..1 right engine
float32 side_engine
