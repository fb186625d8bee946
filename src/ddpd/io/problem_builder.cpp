#include "ddpd/io/problem_builder.hpp"

#include "ddpd/io/config_error.hpp"
#include "ddpd/io/controls_csv.hpp"
#include "ddpd/models/cstr.hpp"
#include "ddpd/models/delayed_rnn.hpp"
#include "ddpd/models/euler_discretization.hpp"
#include "ddpd/models/linear_delayed.hpp"
#include "ddpd/models/pendulum_angle_cost.hpp"
#include "ddpd/models/pendulum_dynamics.hpp"

namespace ddpd::io {

namespace {

// The problem for one model and history, with the config's cost over that model's window.
Problem BuildFor(const ProblemConfig& config, const ModelConfig& m, const Matrix& history) {
  Problem problem;
  if (m.type == "cstr") {
    problem.dynamics = std::make_shared<EulerDiscretization>(std::make_shared<TwoStageCstr>(), m.dt,
                                                             m.delay_steps);
  } else if (m.type == "rnn") {
    problem.dynamics = std::make_shared<DelayedRnnDynamics>(m.rnn_weights);
  } else if (m.type == "pendulum") {
    problem.dynamics = std::make_shared<PendulumDynamics>(m.pendulum);
  } else {
    problem.dynamics = std::make_shared<LinearDelayedDynamics>(m.lag_matrices, m.input_matrix, m.offset);
  }
  const CostConfig& c = config.cost;
  if (c.type == CostConfig::Type::kPendulumAngle) {
    // The angle is read from this model's own coordinates (a pendulum plant of a network
    // problem reads its theta), see ResolveAngleSource.
    const AngleSource source = ResolveAngleSource(c, config.model, m);
    problem.stage_cost = std::make_shared<PendulumAngleCost>(source, c.angle_weight, c.angle_control_weight,
                                                             c.target_angle, m.state_dim);
    problem.terminal_cost = std::make_shared<PendulumAngleCost>(source, c.angle_terminal_weight, 0.0,
                                                                c.target_angle, m.state_dim);
  } else {
    problem.stage_cost = std::make_shared<QuadraticWindowCost>(c.state_weight, c.control_weight,
                                                               c.target, c.window, m.delay_steps);
    problem.terminal_cost = std::make_shared<QuadraticWindowCost>(c.terminal_weight, Matrix(0, 0),
                                                                  c.target, c.window, m.delay_steps);
  }
  problem.horizon = config.horizon;
  problem.time_step = m.dt;
  problem.initial_history = history;
  return problem;
}

}  // namespace

Problem BuildProblem(const ProblemConfig& config) {
  return BuildFor(config, config.model, config.initial_history);
}

Problem BuildPlant(const ProblemConfig& config) {
  const SimulationConfig& s = config.simulation;
  if (!s.has_plant) return BuildProblem(config);
  const CostConfig& c = config.cost;
  const ModelConfig& m = s.plant_model;
  // A quadratic cost is sized for the problem's model; on another plant it must still fit.
  if (c.type != CostConfig::Type::kPendulumAngle &&
      (c.state_weight.rows() != m.state_dim || c.control_weight.rows() != m.control_dim))
    throw ConfigError({{config.Where("simulation.plant.model"), "simulation.plant.model",
                        "expected a plant of the quadratic cost's sizes n = " +
                            std::to_string(c.state_weight.rows()) + ", m = " +
                            std::to_string(c.control_weight.rows()) + " (cost.state_weight at " +
                            config.Where("cost.state_weight") + "), found n = " + std::to_string(m.state_dim) +
                            ", m = " + std::to_string(m.control_dim) +
                            "; give the plant a model of the same sizes or use cost.type pendulum_angle"}});
  return BuildFor(config, s.plant_model, s.plant_history);
}

Matrix BuildInitialControls(const ProblemConfig& config) {
  const int m = config.model.control_dim, N = config.horizon;
  const auto& ic = config.initial_controls;
  switch (ic.kind) {
    case InitialControlsConfig::Kind::kZeros: return Matrix::Zero(m, N);
    case InitialControlsConfig::Kind::kConstant: return ic.constant.replicate(1, N);
    case InitialControlsConfig::Kind::kFile:
      return ReadControlsCsv(ic.file, m, N, config.Where("initial_controls.file"), config.Where("horizon"));
  }
  return Matrix::Zero(m, N);
}

}  // namespace ddpd::io
