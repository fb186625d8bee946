# First order plus dead time (FOPDT), the textbook model of process control: the process output
# y answers a change of the input u only after the dead time theta, then as a first-order lag,
#   tau_p dy/dt = -y + K u(t - theta).
# Here a heat exchanger: y is the outlet temperature and u the steam valve, both deviations from
# the operating point (K and % of travel); time in minutes. The dead time is 2 min, so with
# dt = 0.05 min the model reads u 40 steps back: the window carries the last 40 controls, and
# the policy has a feedback gain on each of them (policy.json, past_control_gains).
# The task: raise y by 1 K (a set-point step) in 20 min with the valve within +-1 %. The cost
# weighs the tracking error against the valve's distance from its new steady state r / K, so
# that the last 2 min of controls (whose effect lands after the horizon, and so is decided by
# the cost alone) hold the steady state instead of closing the valve.
model:
  type: ode
  dt: 0.05                      # min
  integrator: euler
  states: [y]                   # K, outlet temperature deviation
  controls: [u]                 # %, valve opening deviation
  parameters:
    K: 2.0                      # K/%, process gain
    tau_p: 5.0                  # min, time constant
    theta: 2.0                  # min, dead time (transport in the steam line and the shell)
    r: 1.0                      # K, set point
    rho: 0.05                   # weight of the valve's deviation from steady state
  equations:
    y: (-y + K*delay(u, theta))/tau_p
initial_state: [0.0]            # at the operating point
initial_control_history: [0.0]  # the valve was at the operating point before t = 0
horizon: 400                    # 20 min
cost:
  type: expression
  stage: (y - r)^2 + rho*(u - r/K)^2
  terminal: 10*(y - r)^2
constraints:
  control:
    lower: [-1.0]
    upper: [1.0]
solver:
  method: ddp
  max_iterations: 100
output:
  directory: out/fopdt_deadtime
