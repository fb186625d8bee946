# ddpd train: a tiny network trained in about a second (CI and tests only; not a usable model).
data:
  trajectories: 64
  steps: 20
  validation_fraction: 0.25
  seed: 1
network:
  delay_steps: 2
  units: 8
training:
  epochs: 10
  batch_size: 16
  learning_rate: 0.005
  seed: 1
output:
  weights: out/pendulum_rnn_tiny.json
