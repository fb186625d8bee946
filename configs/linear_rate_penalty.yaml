# configs/linear_delayed_discrete.yaml with a penalty on how fast the control changes: the stage
# cost's (u - lag(u, 1))^2 reads the previous control, which the model then carries in its window
# (a state after x1, x2, fed u_i; u_{-1} = 0 before the start). Without it the optimal first
# control is -8.26 (a jump from rest); with it -1.30, and no step changes u by more than 1.31.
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
  type: expression
  stage: x1^2 + 0.1*x2^2 + 0.01*u^2 + 0.5*(u - lag(u, 1))^2
  terminal: 10*x1^2 + x2^2
solver:
  method: ddp
output:
  directory: out/linear_rate_penalty
