# configs/linear_delayed.yaml's model written as a user's own `discrete` model: the equations
# give x_{i+1} directly, lag(x1, 1) is x_{i-1}[x1] (k = 1, active blocks 0 and 1):
#   x_{i+1} = A_0 x_i + A_1 x_{i-1} + B u_i,  A_0 = [[1, 0.1], [0, 0.95]], A_1 = [[0, 0], [0.05, 0]],
#   B = [[0], [0.1]].
# Same cost and solver; reaches the linear model's J and trajectory to round-off
# (tests/test_io_expression_models.cpp).
model:
  type: discrete
  dt: 0.1                       # s, only the time column of the outputs
  states: [x1, x2]
  controls: [u]
  equations:
    x1: x1 + 0.1*x2
    x2: 0.95*x2 + 0.05*lag(x1, 1) + 0.1*u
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
  directory: out/linear_delayed_discrete
