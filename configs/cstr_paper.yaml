# The paper's two-stage CSTR (Fan & Theodorou, Section IV): state delay tau = 0.5 s,
# explicit Euler with dt = 0.05 s (k = 10), N = 100 steps (5 s), P = I, R = 0.1 I, cost over
# the whole delay window, terminal weight P. Full DDP with line search and regularisation.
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
solver:
  method: ddp
  backend: structured
  max_iterations: 100
  line_search: {type: backtracking}
  regularization: {type: state}
initial_controls: zeros
output:
  directory: out/cstr_paper
# Used by `ddpd simulate configs/cstr_paper.yaml --policy RESULT.json` (ignored by solve):
# the paper's noise experiment, Wiener process noise N(0, sigma sqrt(dt)) on every state.
simulation:
  samples: 100
  seed: 1
  noise: 0.01          # sigma
  feedback: all        # none | all | {blocks: [0], states: [1, 2]}
  divergence_bound: 1.0e6
