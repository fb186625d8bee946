# Classic DDP (k = 0) on the true cart-pole (model: cartpole, defaults: cart 1 kg, pole 0.1 kg
# at 0.5 m, friction 0.1 N s/m and 0.01 N m s): from hanging at rest over x = 0 to the pole
# upright with the cart back at the start, in 2.5 s = 125 steps of 0.02 s, the force within
# |u| <= 10 N. The reference for the network swing-up (configs/cartpole_rnn_swingup.yaml).
model:
  type: cartpole
  dt: 0.02
initial_state: at_rest
horizon: 125
cost:
  type: expression
  # x1..x4 = (x, theta, x_dot, theta_dot). The angle enters as 1 + cos(theta) (0 upright,
  # 2 hanging: no wrap-around), the cart position as x^2.
  stage: "(1 + cos(x2)) + 0.5 * x1^2 + 0.001 * u1^2"
  terminal: "100 * (1 + cos(x2)) + 50 * x1^2 + 5 * x3^2 + 5 * x4^2"
constraints:
  control:
    lower: -10.0
    upper: 10.0
solver:
  method: ddp
  max_iterations: 300
initial_controls: [1.0]   # u = 0 at rest is a stationary point of the cost
output:
  directory: out/cartpole_swingup
