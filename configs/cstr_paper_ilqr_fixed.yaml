# The paper's exact CSTR run: iLQR (no second-order dynamics terms), fixed step alpha = 0.4,
# no regularisation, 20 iterations (cost_tolerance 0 so that all 20 are taken).
model:
  type: cstr
  dt: 0.05
  delay: 0.5
initial_state: [0.15, -0.03, 0.1, 0.0]
horizon: 100
cost:
  state_weight: [1, 1, 1, 1]
  control_weight: [0.1, 0.1]
  terminal_weight: [1, 1, 1, 1]
  window: history
solver:
  method: ilqr
  max_iterations: 20
  cost_tolerance: 0
  step_tolerance: 0
  line_search: {type: fixed, alpha: 0.4}
  regularization: {type: none}
output:
  directory: out/cstr_paper_ilqr_fixed
