# The same CSTR without delay (tau = 0, k = 0): classic DDP, the paper's comparison case.
model:
  type: cstr
  dt: 0.05
  delay: 0.0
initial_state: [0.15, -0.03, 0.1, 0.0]
horizon: 100
cost:
  state_weight: [1, 1, 1, 1]
  control_weight: [0.1, 0.1]
  terminal_weight: [1, 1, 1, 1]
  window: history
solver:
  method: ddp
output:
  directory: out/cstr_nodelay
