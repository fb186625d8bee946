# A linear system with one delayed state term: x_{i+1} = A_0 x_i + A_1 x_{i-1} + B u_i.
# k = len(A) - 1 = 1. With regularisation off, full DDP solves this linear-quadratic problem
# exactly in one iteration (the second only confirms convergence).
model:
  type: linear
  dt: 0.1
  A:
    - [[1.0, 0.1], [0.0, 0.95]]    # A_0 multiplies x_i
    - [[0.0, 0.0], [0.05, 0.0]]    # A_1 multiplies x_{i-1}
  B: [[0.0], [0.1]]
initial_state: [1.0, 0.0]
horizon: 50
cost:
  state_weight: [1.0, 0.1]
  control_weight: 0.01
  terminal_weight: [[10, 0], [0, 1]]
  target: [0.0, 0.0]
  window: current
solver:
  method: ddp
  regularization: {type: none}
output:
  directory: out/linear_delayed
