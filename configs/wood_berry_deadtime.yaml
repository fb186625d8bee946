# The Wood-Berry distillation column (Wood and Berry, 1973), the classic two-input two-output
# process with a different dead time on each path. Outputs: the top and bottom methanol
# compositions (mol %, deviations); inputs: the reflux u1 and steam u2 flows (lb/min,
# deviations); time in minutes. Each transfer function g e^{-theta s} / (tau s + 1) is one
# first-order state, so the four paths are four states with dead times of 1, 3, 7 and 3 min:
# u1 is read 1 min and 7 min back, u2 3 min back (the same lag on two paths is one value).
# With dt = 0.25 min those are lags of 4, 28 and 12 steps; the window carries u1's last 28 and
# u2's last 12 controls.
# The task: raise the top composition by 1 mol % and hold the bottom one, in 60 min, with
# both flows within +-1.5 lb/min. The valves' distance from their steady state (u1 = 0.1570,
# u2 = 0.0534 for these set points) is weighed lightly so that the controls at the end of the
# horizon, whose effect lands after it, hold the steady state.
model:
  type: ode
  dt: 0.25                      # min
  integrator: euler
  states: [x11, x12, x21, x22]  # mol %, the four first-order paths
  controls: [u1, u2]            # lb/min, reflux and steam
  parameters:
    u1_ss: 0.156983             # lb/min, steady reflux for the set points
    u2_ss: 0.053407             # lb/min, steady steam
  equations:
    x11: (-x11 + 12.8*delay(u1, 1.0))/16.7
    x12: (-x12 - 18.9*delay(u2, 3.0))/21.0
    x21: (-x21 + 6.6*delay(u1, 7.0))/10.9
    x22: (-x22 - 19.4*delay(u2, 3.0))/14.4
initial_state: [0, 0, 0, 0]
horizon: 240                    # 60 min
cost:
  type: expression
  stage: (x11 + x12 - 1)^2 + (x21 + x22)^2 + 0.1*((u1 - u1_ss)^2 + (u2 - u2_ss)^2)
  terminal: 10*((x11 + x12 - 1)^2 + (x21 + x22)^2)
constraints:
  control:
    lower: [-1.5, -1.5]
    upper: [1.5, 1.5]
solver:
  method: ddp
  max_iterations: 100
output:
  directory: out/wood_berry_deadtime
