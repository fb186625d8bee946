# The Dadebo-Luus CSTR setting on a fine grid: tau = 0.1 s, t in [0, 2] s at dt = 1 ms
# (k = 100 delay steps, N = 2000), cost J = integral of (|x|^2 + 0.1 |u|^2) dt on the current
# state only, no terminal term. As a per-step cost 1/2 x^T P x + 1/2 u^T R u that is
# P = 2 dt I = 0.002 I and R = 0.2 dt I = 0.0002 I.
model:
  type: cstr
  dt: 0.001
  delay: 0.1
initial_state: [0.15, -0.03, 0.1, 0.0]
horizon: 2000
cost:
  state_weight: 0.002
  control_weight: 0.0002
  terminal_weight: 0
  window: current
solver:
  method: ddp
output:
  directory: out/cstr_luus_fine
