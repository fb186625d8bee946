# Classic DDP (k = 0) on the true pendulum of the paper's Section V, the reference for the
# swing-up on the learned network (configs/pendulum_rnn_swingup.yaml): from the hanging rest
# (theta = 0, theta_dot = 0) to upright (theta = pi) in 1 s = 50 steps of dt = 0.02 s, with the
# paper authors' weights (angle 1, control 0.0008) and physics (m = 0.1, l = 1, c = 0.01,
# g = 9.8; the input is an angular acceleration), one RK4 step per dt.
model:
  type: pendulum
  dt: 0.02              # s
  substeps: 1           # RK4 steps per dt
  mass: 0.1             # kg
  length: 1.0           # m
  damping: 0.01
  gravity: 9.8          # m/s^2
initial_state: [0.0, 0.0]   # (theta, theta_dot): hanging at rest
horizon: 50
cost:
  type: pendulum_angle
  angle_weight: 1         # per step: 1 * (1 - cos(theta - target))
  control_weight: 0.0008  # per step: 1/2 * 0.0008 * u^2
  # The 50 running terms weigh the whole swing; without a terminal term the optimum ends
  # 9 degrees short of upright (it stops paying once the remaining steps are few). 10 weighs the
  # final angle like the last 10 steps (0.2 s) of running cost: the end error drops to ~3
  # degrees while J changes by 0.1% (measured: 38.92 without, 38.96 with).
  terminal_weight: 10
  target_angle: 3.141592653589793   # pi: upright
  angle_from: state                 # the pendulum's own theta (the default for this model)
solver:
  method: ddp
  max_iterations: 200
# u = 0 from the hanging rest is a stationary point of this cost (the gradient of
# 1 - cos(theta - pi) vanishes at theta = 0), where DDP stops at once with J = 2 N + terminal.
# A small constant push breaks the symmetry; from 0.1, 1 or 5 the same optimum is reached.
initial_controls: [1.0]
output:
  directory: out/pendulum_swingup
