# Two heated tanks in a loop with transport delays (an `ode` model with two distinct delays on
# different states). Water leaves tank 1 through a pipe and reaches tank 2 tau_12 = 0.6 s later;
# part of tank 2's outflow is recycled to tank 1 through a longer pipe, tau_21 = 1.5 s. Each
# tank has a heater whose power saturates (tanh). States are temperature deviations from the
# operating point, in kelvin (T1, T2); controls are the heater commands (dimensionless, the
# heater gives gain*tanh(u) K/s); times in seconds. Explicit Euler with dt = 0.05 s:
# delay(T1, tau_12) is lag 12, delay(T2, tau_21) lag 30, so k = 30 and the active blocks are
# 0, 12 and 30. The cost drives both tanks from 5 K and 3 K above the operating point back to
# it over 10 s (horizon 200) with a small heater effort.
model:
  type: ode
  dt: 0.05
  integrator: euler
  states: [T1, T2]              # K, deviation from the operating point
  controls: [q1, q2]            # heater commands; power = gain*tanh(q) in K/s
  parameters:
    theta1: 2.0                 # s, residence time of tank 1
    theta2: 3.0                 # s, residence time of tank 2
    r: 0.4                      # recycled fraction of tank 2's outflow
    gain: 2.0                   # K/s, the heaters' saturation
    tau_12: 0.6                 # s, pipe from tank 1 to tank 2
    tau_21: 1.5                 # s, recycle pipe from tank 2 to tank 1
  equations:
    T1: (r*delay(T2, tau_21) - T1)/theta1 + gain*tanh(q1)
    T2: (delay(T1, tau_12) - T2)/theta2 + gain*tanh(q2)
initial_state: [5.0, 3.0]       # the history is held at this state (k + 1 = 31 states)
horizon: 200
cost:
  state_weight: [1, 1]
  control_weight: [0.5, 0.5]
  terminal_weight: [10, 10]
  window: current
solver:
  method: ddp
  max_iterations: 100
initial_controls: zeros
output:
  directory: out/heated_tanks_transport
