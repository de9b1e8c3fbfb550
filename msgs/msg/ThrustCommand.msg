# A command for the lander, answering one state. In lock-step mode the sim node applies it
# only if (episode, step) is the state it published last; in real-time mode it holds the
# newest valid command.

# The state this command answers.
uint64 episode
uint32 step

# Discrete landers (parameter continuous = false) read this:
# 0 no-op, 1 left orientation engine, 2 main engine, 3 right orientation engine.
int32 action

# Continuous landers (continuous = true) read this: [main, lateral], each in [-1, 1].
# main <= 0 is off, (0, 1] is 50%..100% power; |lateral| <= 0.5 is off, beyond it the
# left (< -0.5) or right (> 0.5) engine fires at |lateral| power.
float32[2] throttle
