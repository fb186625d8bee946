# ddpd train at the size of the paper's pendulum experiment (train_pendulum_paper.yaml: 12,500
# trajectories, batch 128, 1000 epochs), on the cart-pole of train_cartpole.yaml. Not run for
# this release: about 2.5x the trajectories and 4x the epochs of train_cartpole.yaml at half
# the Adam steps per epoch, so roughly 10x its time (hours with one thread).
# The network (k = 3, 32 units of which 3 visible) sees the cart's position and the pole tip's
# position relative to the cart, never a velocity.
plant:
  type: cartpole        # cart 1 kg, pole 0.1 kg at 0.5 m, friction 0.1 N s/m and 0.01 N m s
  dt: 0.02
  position_scale: 0.25  # observed 0.25 x: |x| < 4 m stays inside tanh's range (the data's
                        # cart reaches 2 m in 9 of 10 trajectories, the swing-up 0.65 m)
observation:
  type: cartpole_positions  # (0.25 x, 0.9 sin theta, -0.9 cos theta)
excitation:
  sinusoid_fraction: 0.5
  input_bound: [10]     # N: the swing-up's force limit (configs/cartpole_rnn_swingup.yaml)
  min_frequency: 0.5    # Hz: slower pushes drive the cart metres away
  max_frequency: 2.0
data:
  trajectories: 12500
  steps: 125            # 2.5 s at 20 ms: the swing-up's horizon
  validation_fraction: 0.1
  seed: 0
network:
  delay_steps: 3
  units: 32
training:
  epochs: 1000
  batch_size: 128
  learning_rate: 0.001
  final_learning_rate: 0.00005
  seed: 0
  threads: 0           # all cores
output:
  weights: out/cartpole_rnn_paper.json
