# An epidemic with an incubation delay, integrated with `integrator: rk4`. Fractions of the
# population: S susceptible, I infectious, R removed. Someone infected at time t - tau becomes
# infectious at t (the incubation period tau = 4 days), so the inflow into I is the infection
# rate of tau days ago (the exposed, 1 - S - I - R, are implicit). The control u is an extra
# removal rate of the infectious (testing and isolation, per day); beta is the transmission
# rate per day, gamma the recovery rate per day. Time in days; dt = 0.5 day,
# horizon 120 steps = 60 days; tau / dt = 8 steps. With rk4 the delayed S and I at the stage
# times t_i + dt/2 and t_i + dt are interpolated between neighbouring grid states, so the lags
# 7 and 8 are both active (k = 8; active blocks 0, 7, 8).
# The cost (cost.type: expression) weighs the infectious fraction against the social cost of
# isolation, u^2, and the terminal cost the infectious fraction left at day 60.
model:
  type: ode
  dt: 0.5
  integrator: rk4
  states: [S, I, R]             # fractions of the population
  controls: [u]                 # 1/day, isolation rate of the infectious
  parameters:
    beta: 0.5                   # 1/day, contacts that transmit
    gamma: 0.2                  # 1/day, recovery (5 days infectious)
    tau: 4.0                    # days, incubation
  equations:
    S: -beta*S*I
    I: beta*delay(S, tau)*delay(I, tau) - (gamma + u)*I
    R: (gamma + u)*I
initial_state: [0.97, 0.03, 0.0]
horizon: 120
cost:
  type: expression
  stage: 50*I^2 + I + 0.5*u^2
  terminal: 100*I
solver:
  method: ddp
  max_iterations: 100
initial_controls: zeros
output:
  directory: out/sir_incubation_rk4
