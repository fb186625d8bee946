# The paper's two-stage CSTR (configs/cstr_paper.yaml) with a limit on the second reactor's
# temperature deviation: x4 <= 0.02 at every step (unconstrained, the optimum peaks at
# x4 = 0.036 at t = 0.4 s and is above 0.02 for 15 steps). Solved by the augmented-Lagrangian
# outer loop around Delayed DDP; constraints.csv lists each step's value and multiplier
# (docs/config.md, `constraints`).
# `ddpd bench configs/cstr_state_limit.yaml` times it (scripts/bench_constraints.sh compares it
# with the unconstrained and box-limited solves).
model:
  type: cstr
  dt: 0.05          # s
  delay: 0.5        # s; k = delay / dt = 10
initial_state: [0.15, -0.03, 0.1, 0.0]   # constant history on [-tau, 0]
horizon: 100
cost:
  state_weight: [1, 1, 1, 1]
  control_weight: [0.1, 0.1]
  terminal_weight: [1, 1, 1, 1]
  window: history
constraints:
  path:
    - x4 <= 0.02
solver:
  method: ddp
  max_iterations: 100
initial_controls: zeros
output:
  directory: out/cstr_state_limit
