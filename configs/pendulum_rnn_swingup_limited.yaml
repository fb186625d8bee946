# The torque-limited swing-up of configs/pendulum_swingup_limited.yaml (|u| <= 5, 3 s) solved by
# Delayed DDP on the learned network data/pendulum_rnn.json (k = 3), as
# configs/pendulum_rnn_swingup.yaml does for the unlimited one. Its simulation: section runs the
# policy on the true pendulum with the current-position gains, the control saturated at the
# same limits (simulation.saturate defaults to true when constraints are given).
model:
  type: rnn
  weights: data/pendulum_rnn.json
initial_state: at_rest
horizon: 150
cost:
  type: pendulum_angle
  angle_weight: 1
  control_weight: 0.0008
  terminal_weight: 100     # as configs/pendulum_swingup_limited.yaml
  target_angle: 3.141592653589793
  angle_from: visible
constraints:
  control:
    lower: -5.0
    upper: 5.0
solver:
  method: ddp
  max_iterations: 200
initial_controls: [1.0]
output:
  directory: out/pendulum_rnn_swingup_limited
simulation:
  plant:
    model: {type: pendulum, dt: 0.02}
    initial_state: [0.0, 0.0]
  samples: 1
  noise: 0
  feedback: {blocks: [0], states: [1, 2]}
