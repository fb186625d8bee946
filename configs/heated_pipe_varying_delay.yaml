# The heated tanks of heated_tanks_transport.yaml with a pipe whose transport delay varies: the
# water from tank 1 reaches tank 2 through a pipe of volume Vp, so its dead time is Vp / w with
# w the flow through the pipe, a control (the pump). A faster flow brings tank 1's temperature
# sooner and mixes tank 2 harder (T2's rate is w times the temperature difference), but costs
# pump effort around the nominal w = 1. The flow's limits keep the delay inside the window:
# w in [0.5, 2] gives Vp / w in [0.615, 2.46] s <= max_delay = 2.5 s (50 steps of dt = 0.05;
# every block is active, since which slots the delay reads depends on w). delay(T1, Vp/w) is
# the cubic (Catmull-Rom) interpolation of the window slots, with exact first and second
# derivatives through the delay itself (ddpd check): smooth in w, where the linear one has a
# kink at every whole step that the optimiser would stall on. The second derivatives through
# the delay make Q_uu indefinite in w early on, which regularising the controls handles.
# States: temperature deviations in K; controls: heater commands (dimensionless) and the flow;
# times in seconds.
model:
  type: ode
  dt: 0.05
  integrator: euler
  states: [T1, T2]              # K, deviation from the operating point
  controls: [q1, q2, w]         # heater commands; pump flow (volumes per second)
  max_delay: 2.5                # s, the longest delay the window must hold
  delay_interpolation: cubic
  parameters:
    theta1: 2.0                 # s, residence time of tank 1
    V2: 3.0                     # tank 2's volume (in pipe flow-seconds at w = 1)
    r: 0.4                      # recycled fraction of tank 2's outflow
    gain: 2.0                   # K/s, the heaters' saturation
    Vp: 1.23                    # pipe volume: the dead time is Vp / w seconds
    tau_21: 1.5                 # s, recycle pipe from tank 2 to tank 1
  equations:
    T1: (r*delay(T2, tau_21) - T1)/theta1 + gain*tanh(q1)
    T2: w*(delay(T1, Vp/w) - T2)/V2 + gain*tanh(q2)
initial_state: [5.0, 3.0]       # the history is held at this state
horizon: 200
cost:
  type: expression
  stage: T1^2 + T2^2 + 0.5*q1^2 + 0.5*q2^2 + 2*(w - 1)^2
  terminal: 10*T1^2 + 10*T2^2
constraints:
  control:
    lower: [-.inf, -.inf, 0.5]
    upper: [.inf, .inf, 2.0]
solver:
  method: ddp
  max_iterations: 200
  regularization: {type: control}
initial_controls: [0, 0, 1]
output:
  directory: out/heated_pipe_varying_delay
