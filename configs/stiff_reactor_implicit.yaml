# A stiff reactor: a fast reversible dimerisation 2A <-> B (kf, kb) beside a slow conversion
# B -> C (k2), the product. The control u is the feed concentration of A (the feed dilutes at
# D per second); a fraction r of the reactor's A returns through a recycle line after tau s.
# The fast equilibrium relaxes at about kb + 4 kf a > 100 per second, the product builds up
# over seconds: at dt = 0.05 s explicit Euler's step factor |1 + dt lambda| exceeds 4 and its
# steps blow up, while `integrator: implicit_euler` (Newton per step, docs/expressions.md) follows
# the slow dynamics. The cost holds the product at c = 0.3 with a mild feed penalty.
model:
  type: ode
  dt: 0.05
  integrator: implicit_euler
  newton_tolerance: 1e-10       # the defaults, written out
  newton_max_iterations: 20
  states: [a, b, c]             # concentrations of A, B, C
  controls: [u]                 # feed concentration of A
  parameters: {kf: 500, kb: 100, k2: 1, D: 0.5, r: 0.5, tau: 0.5}
  equations:
    a: D*(u - a) + r*(delay(a, tau) - a) - 2*kf*a^2 + 2*kb*b
    b: kf*a^2 - (kb + k2 + D)*b
    c: k2*b - D*c
initial_state: [0, 0, 0]
horizon: 100
cost:
  type: expression
  stage: 10*(c - 0.3)^2 + 0.1*(u - 1)^2
  terminal: 10*(c - 0.3)^2
solver:
  method: ddp
  max_iterations: 100
initial_controls: zeros
output:
  directory: out/stiff_reactor_implicit
