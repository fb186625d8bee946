# Delayed DDP on the learned cart-pole network (the paper's second network experiment): the
# delayed recurrent network data/cartpole_rnn.json (k = 3, trained by
# `ddpd train configs/train_cartpole.yaml` on positions only) swings the pole from hanging to
# upright in 2.5 s = 125 steps of 0.02 s and brings the cart back near its start, the force
# within |u| <= 10 N (the training range). The initial window is the network's rest window:
# the observed hanging cart-pole at x = 0, hidden units 0.
# The network's visible states x1..x3 are (0.25 x, 0.9 sin theta, -0.9 cos theta), so
# 1 + cos theta = 1 - x3 / sqrt(x2^2 + x3^2 + 0.01) (independent of the radius the network keeps) and
# x^2 = 16 x1^2: the same weights as the classic reference configs/cartpole_swingup.yaml.
model:
  type: rnn
  weights: data/cartpole_rnn.json
initial_state: at_rest
horizon: 125
cost:
  type: expression
  stage: "(1 - x3 / sqrt(x2^2 + x3^2 + 0.01)) + 8 * x1^2 + 0.001 * u1^2"
  terminal: "100 * (1 - x3 / sqrt(x2^2 + x3^2 + 0.01)) + 800 * x1^2"
constraints:
  control:
    lower: -10.0
    upper: 10.0
solver:
  method: ddp
  max_iterations: 300
initial_controls: [1.0]   # u = 0 at rest is a stationary point of the cost
output:
  directory: out/cartpole_rnn_swingup
# `ddpd simulate`: the plant is the one recorded in the weights file (the true cart-pole, from
# hanging at rest); the policy acts on its observed positions. Open loop:
#   --set simulation.feedback=none; position gains: {blocks: [0], states: [1, 2, 3]}.
simulation:
  samples: 1
  noise: 0
  feedback: {blocks: [0], states: [1, 2, 3]}
