# ddpd train: the default pendulum model. data/pendulum_rnn.json was made from this file with
#   ddpd train configs/train_pendulum.yaml -o data/pendulum_rnn.json
# (481 s on the 2-core test machine; validation RMSE 0.0259 over the 50-step open-loop rollout).
# The paper's network (k = 3, 32 units of which 2 visible) on 8,000 instead of 12,500
# trajectories and 400 instead of 1000 epochs (train_pendulum_paper.yaml), with batches of 64
# (twice the Adam steps of 128 per epoch at the same cost) and a decaying learning rate.
pendulum:             # the true system (defaults of the paper authors' code)
  mass: 0.1
  length: 1.0
  damping: 0.01
  gravity: 9.8
  dt: 0.02
  substeps: 1
  observation_scale: 0.9
data:
  trajectories: 8000
  steps: 50           # 1 s at 20 ms
  input_bound: 100    # |u| <= 100 rad/s^2: the swing-up starts with a push of about 100
  sinusoid_fraction: 0.5
  min_frequency: 0.2  # Hz
  max_frequency: 2.0
  validation_fraction: 0.1
  seed: 0
network:
  delay_steps: 3
  units: 32
  visible: 2
training:
  epochs: 400
  batch_size: 64
  learning_rate: 0.002
  final_learning_rate: 0.00003
  seed: 0
  threads: 2          # a batch of 64 is one shard: threads only speed up the validation pass
output:
  weights: out/pendulum_rnn.json
