# Delayed DDP on the learned network (paper Section V, figure pend): the delayed recurrent
# network data/pendulum_rnn.json (k = 3, trained by `ddpd train configs/train_pendulum.yaml`
# from positions only) is swung from the hanging rest to upright in 1 s = 50 steps of 0.02 s.
# The cost reads the angle from the network's two visible states (scaled sin, -cos of theta).
# The initial window is the network's rest window, the same one every training sequence
# started from: visible = observation of the hanging pendulum, hidden units = 0.
model:
  type: rnn
  weights: data/pendulum_rnn.json
initial_state: at_rest
horizon: 50
cost:
  type: pendulum_angle
  angle_weight: 1          # the paper authors' weights
  control_weight: 0.0008
  terminal_weight: 10      # as configs/pendulum_swingup.yaml, for a like-for-like comparison
  target_angle: 3.141592653589793
  angle_from: visible
solver:
  method: ddp
  max_iterations: 200
# u = 0 at rest is a stationary point of the angle cost (zero gradient): start with a push.
initial_controls: [1.0]
output:
  directory: out/pendulum_rnn_swingup
# `ddpd simulate` on the true pendulum: the policy acts on the observed visible coordinates,
# with the current-time gains of the visible states only (the paper's choice).
simulation:
  plant:
    model: {type: pendulum, dt: 0.02}
    initial_state: [0.0, 0.0]
  samples: 1
  noise: 0
  feedback: {blocks: [0], states: [1, 2]}
