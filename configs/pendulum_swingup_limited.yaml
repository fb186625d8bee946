# A torque-limited swing-up on the true pendulum (issue 14): the same pendulum and cost as
# configs/pendulum_swingup.yaml, but the input (an angular acceleration) is limited to
# |u| <= 5 rad/s^2, about half of g/l = 9.8: the pendulum cannot be lifted directly (the
# unlimited 1 s swing-up of pendulum_swingup.yaml peaks at 68) and must be pumped, swinging back and forth twice
# before it goes over the top. That takes longer than 1 s: 3 s = 150 steps of 0.02 s.
model:
  type: pendulum
  dt: 0.02
  substeps: 1
  mass: 0.1
  length: 1.0
  damping: 0.01
  gravity: 9.8
initial_state: [0.0, 0.0]   # hanging at rest
horizon: 150
cost:
  type: pendulum_angle
  angle_weight: 1
  control_weight: 0.0008
  # 100: with the pumping the optimum of 10 (as in pendulum_swingup.yaml) ends 3 degrees short
  # of upright; 100 holds it within 0.3 degrees (measured: J 207.90 with 10, 207.91 with 100).
  terminal_weight: 100
  target_angle: 3.141592653589793
  angle_from: state
constraints:
  control:
    lower: -5.0
    upper: 5.0
solver:
  method: ddp
  max_iterations: 200
initial_controls: [1.0]   # u = 0 at rest is a stationary point (see pendulum_swingup.yaml)
output:
  directory: out/pendulum_swingup_limited
