// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/config/registry/problem_builder.hpp"

#include "ddpd/config/config_error.hpp"
#include "ddpd/config/registry/model_types/expression.hpp"
#include "ddpd/formats/column_names.hpp"
#include "ddpd/formats/controls_csv.hpp"

namespace ddpd::io {

namespace {

// The problem for one model and history, with the config's cost over that model's window.
Problem BuildFor(const ProblemConfig& config, const ModelConfig& model, const Matrix& history) {
  Problem problem;
  problem.dynamics = BuildDynamics(model);
  problem.stage_cost = config.cost.spec->BuildStage(config.model, model);
  problem.terminal_cost = config.cost.spec->BuildTerminal(config.model, model);
  problem.horizon = config.horizon;
  problem.time_step = model.dt;
  // Only the user's own model names its columns: the built-in types' state names (theta, ...)
  // serve their observations, and their outputs keep x1..xn, u1..um.
  if (model.As<ExpressionModelSpec>()) {
    problem.state_names = model.spec->StateNames(model);
    problem.control_names = model.spec->ControlNames(model);
  }
  problem.initial_history = WithControlHistory(
      history, *problem.dynamics, config.initial_control_history, problem.control_names);
  return problem;
}

// The columns a controls file names: the model's own control names, else u1..um.
std::vector<std::string> ControlNamesOf(const ModelConfig& model) {
  if (model.As<ExpressionModelSpec>()) {
    std::vector<std::string> names = model.spec->ControlNames(model);
    if (static_cast<int>(names.size()) == model.control_dim) return names;
  }
  return NumberedNames("u", model.control_dim);
}

}  // namespace

Problem BuildProblem(const ProblemConfig& config) {
  Problem problem = BuildFor(config, config.model, config.initial_history);
  problem.control_bounds = config.control_bounds;
  problem.constraints = CompileConstraints(config.constraints, config.model);
  return problem;
}

Problem BuildPlant(const ProblemConfig& config) {
  const SimulationConfig& s = config.simulation;
  if (!s.has_plant) return BuildProblem(config);
  if (const std::string why = config.cost.spec->PlantIssue(config, s.plant_model); !why.empty())
    throw ConfigError({{config.Where("simulation.plant.model"), "simulation.plant.model", why}});
  return BuildFor(config, s.plant_model, s.plant_history);
}

Problem BuildMpcPlant(const ProblemConfig& config) {
  const MpcConfig& c = config.mpc;
  Problem plant;
  if (!c.has_plant) {
    plant = BuildFor(config, config.model, config.initial_history);
  } else {
    if (const std::string why = config.cost.spec->PlantIssue(config, c.plant_model); !why.empty())
      throw ConfigError({{config.Where("mpc.plant.model"), "mpc.plant.model", why}});
    plant = BuildFor(config, c.plant_model, c.plant_history);
  }
  plant.horizon = c.receding_horizon.steps;
  return plant;
}

Matrix BuildInitialControls(const ProblemConfig& config) {
  const int m = config.model.control_dim, N = config.horizon;
  const auto& ic = config.initial_controls;
  switch (ic.kind) {
    case InitialControlsConfig::Kind::kZeros:
      return Matrix::Zero(m, N);
    case InitialControlsConfig::Kind::kConstant:
      return ic.constant.replicate(1, N);
    case InitialControlsConfig::Kind::kFile:
      return ReadControlsCsv(ic.file, ControlNamesOf(config.model), N,
                             config.Where("initial_controls.file"), config.Where("horizon"));
  }
  return Matrix::Zero(m, N);
}

}  // namespace ddpd::io
