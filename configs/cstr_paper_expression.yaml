# The paper's two-stage CSTR (configs/cstr_paper.yaml) written as a user's own `ode` model: the
# same equations as the built-in `cstr` (README, model equations), explicit Euler with dt =
# 0.05 s, the state delay tau = 0.5 s (k = 10) on x1 and x2 entering the second tank.
# Reaches the built-in's J in the same iterations (README "Performance").
model:
  type: ode
  dt: 0.05
  integrator: euler
  states: [x1, x2, x3, x4]      # concentrations x1, x3; temperatures x2, x4
  controls: [u1, u2]            # the two coolant flows
  parameters: {tau: 0.5}        # s; --set model.parameters.tau=0.3 sweeps the delay
  equations:
    x1: 0.5 - x1 - (x1 + 0.5)*exp(25*x2/(x2 + 2))
    x2: -2*(x2 + 0.25) - u1*(x2 + 0.25) + (x1 + 0.5)*exp(25*x2/(x2 + 2))
    x3: delay(x1, tau) - x3 - (x3 + 0.25)*exp(25*x4/(x4 + 2)) + 0.25
    x4: delay(x2, tau) - 2*x4 - u2*(x4 + 0.25) + (x3 + 0.25)*exp(25*x4/(x4 + 2)) - 0.25
initial_state: [0.15, -0.03, 0.1, 0.0]
horizon: 100
cost:
  state_weight: [1, 1, 1, 1]
  control_weight: [0.1, 0.1]
  terminal_weight: [1, 1, 1, 1]
  window: history
solver:
  method: ddp
  max_iterations: 100
initial_controls: zeros
output:
  directory: out/cstr_paper_expression
