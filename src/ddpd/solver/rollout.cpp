// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/solver/rollout.hpp"

#include <algorithm>
#include <cmath>

#include "ddpd/solver/feedback_law.hpp"
#include "ddpd/solver/workspace_size.hpp"

namespace ddpd {

RolloutWorkspace::RolloutWorkspace(const Problem& problem)
    : scratch(problem.dynamics->CreateScratch()),
      costs(problem),
      deviation(problem.state_dim()),
      control(problem.control_dim()) {}

WorkspaceSize RolloutWorkspaceSize(const SolverDimensions& d) { return {d.n + d.m, 0, 2}; }

double TrajectoryCost(const Problem& problem, const Trajectory& traj, RolloutWorkspace& ws) {
  double cost = 0.0;
  for (int i = 0; i < problem.horizon; ++i)
    cost += problem.stage_cost->Value(traj.window(i), traj.controls.col(i), ws.costs.stage.get());
  return cost + problem.terminal_cost->Value(traj.window(problem.horizon), Vector(),
                                             ws.costs.terminal.get());
}

bool RolloutOpenLoop(const Problem& problem, Trajectory& traj, RolloutWorkspace& ws) {
  double cost = 0.0;
  for (int i = 0; i < problem.horizon; ++i) {
    const WindowView w = traj.window(i);
    problem.dynamics->Next(w, traj.controls.col(i), traj.state(i + 1), ws.scratch.get());
    cost += problem.stage_cost->Value(w, traj.controls.col(i), ws.costs.stage.get());
    if (!traj.state(i + 1).allFinite() || !std::isfinite(cost)) return false;
  }
  cost +=
      problem.terminal_cost->Value(traj.window(problem.horizon), Vector(), ws.costs.terminal.get());
  traj.cost = cost;
  return std::isfinite(cost);
}

bool RolloutClosedLoop(const Problem& problem, const Trajectory& nominal, const Policy& policy,
                       double alpha, Trajectory& candidate, RolloutWorkspace& ws) {
  const int n = problem.state_dim();
  const FeedbackShape shape{n, problem.num_delays() + 1, n};
  const ControlBounds& bounds = problem.control_bounds;
  const auto deviation = [&](int t) -> const Vector& {
    ws.deviation = candidate.state(t) - nominal.state(t);
    return ws.deviation;
  };
  double cost = 0.0;
  for (int i = 0; i < problem.horizon; ++i) {
    ws.control = nominal.controls.col(i) + alpha * policy.feedforward.col(i);
    AddFeedback(policy.gains[i], i, shape, deviation, ws.control);
    if (bounds.active())  // the forward pass of box DDP: every control into the box
      ws.control = ws.control.cwiseMax(bounds.lower).cwiseMin(bounds.upper);
    candidate.controls.col(i) = ws.control;
    const WindowView w = candidate.window(i);
    problem.dynamics->Next(w, ws.control, candidate.state(i + 1), ws.scratch.get());
    cost += problem.stage_cost->Value(w, ws.control, ws.costs.stage.get());
    if (!ws.control.allFinite() || !candidate.state(i + 1).allFinite() || !std::isfinite(cost))
      return false;
  }
  cost += problem.terminal_cost->Value(candidate.window(problem.horizon), Vector(),
                                       ws.costs.terminal.get());
  candidate.cost = cost;
  return std::isfinite(cost);
}

}  // namespace ddpd
