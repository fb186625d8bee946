# ddpd train at the size of the paper's Section V: 12,500 trajectories of 1 s at 20 ms, k = 3,
# 32 units of which 2 visible, Adam with batch 128, 1000 epochs. Measured on the 2-core test
# machine with the portable build: 1.0-1.1 s per epoch with 2 threads (1.7-1.8 s with 1), so
# about 18 minutes (30 with one thread) for the 1000 epochs; the DDPD_NATIVE build with the fast
# tanh takes about a third of that CPU per epoch (README, Performance; not run to the end).
pendulum:
  mass: 0.1
  length: 1.0
  damping: 0.01
  gravity: 9.8
  dt: 0.02
  substeps: 1
  observation_scale: 0.9
data:
  trajectories: 12500
  steps: 50
  input_bound: 100
  sinusoid_fraction: 0.5
  min_frequency: 0.2
  max_frequency: 2.0
  validation_fraction: 0.1
  seed: 0
network:
  delay_steps: 3
  units: 32
  visible: 2
training:
  epochs: 1000
  batch_size: 128
  learning_rate: 0.001
  final_learning_rate: 0.00005
  seed: 0
  threads: 2
output:
  weights: out/pendulum_rnn_paper.json
