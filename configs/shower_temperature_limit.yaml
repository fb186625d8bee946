# A shower with an anti-scald limit: a state constraint on a system with transport delay, solved
# open loop and by MPC (`ddpd mpc` re-solves with the constraints at every step).
# The mixing valve u (0: all cold, 1: all hot) moves its spool v as a first-order lag; the mixed
# water Tc + (Th - Tc) v needs theta = 1 s to travel the pipe to the shower head, where the
# temperature Tm follows it with the pipe's own lag. Temperatures in degC, time in seconds.
# Explicit Euler with dt = 0.1 s: delay(v, theta) is lag 10, so the window holds 11 states.
# The dial asks for 48 degC; the bather would rather stay below 44 degC (a soft, quadratic
# limit, traded against the dial) and must never get more than 45 degC (a hard limit). Starting
# with cold water in the pipe, the plan opens the valve fully for 1.2 s, shuts it for a moment
# and holds 0.6 (45 degC mixed) from 1.5 s on, before the water it mixed reaches the head; from
# 2.5 s on Tm runs along the hard limit (constraints.csv: active, with a positive multiplier).
# Without the path limits the optimum holds 48 degC.
model:
  type: ode
  dt: 0.1                       # s
  integrator: euler
  states: [v, Tm]               # valve spool position (0..1); degC at the shower head
  controls: [u]                 # valve command, 0 (cold) .. 1 (hot)
  parameters:
    Th: 65.0                    # degC, hot supply
    Tc: 15.0                    # degC, cold supply
    tau_v: 0.5                  # s, valve lag
    tau_m: 1.0                  # s, pipe and head lag
    theta: 1.0                  # s, transport delay of the mixed water in the pipe
    dial: 48.0                  # degC, what the bather asked for
  equations:
    v: (u - v)/tau_v
    Tm: (Tc + (Th - Tc)*delay(v, theta) - Tm)/tau_m
initial_state: [0.0, 15.0]      # cold water in the pipe; the history is held there
horizon: 150                    # 15 s
cost:
  type: expression
  stage: (Tm - dial)^2 + 2*(u - (dial - Tc)/(Th - Tc))^2
  terminal: 10*(Tm - dial)^2
constraints:
  control: {lower: [0.0], upper: [1.0]}
  path:
    - Tm <= 45                                                      # hard: never scald
    - {expr: Tm - 44, type: "<=", soft: {weight: 1, penalty: l2}}   # comfort, soft
solver:
  method: ddp
  max_iterations: 200
initial_controls: zeros
mpc:
  steps: 150                    # the same 15 s in closed loop
  horizon: 50                   # 5 s prediction, receding
  max_iterations: 10
  samples: 1
  noise: 0
output:
  directory: out/shower_temperature_limit
