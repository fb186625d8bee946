// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A delayed optimal control problem: minimise J = sum_{i<N} L(w_i,u_i) + L_N(w_N) subject to
// x_{i+1} = f(w_i, u_i) from the given history x_0, x_{-1}, ..., x_{-k}.
// History states before time 0 are constants; their cost terms stay in J.

#include <memory>
#include <string>
#include <vector>

#include "ddpd/model/control_bounds.hpp"
#include "ddpd/model/delayed_dynamics.hpp"
#include "ddpd/model/path_constraint.hpp"
#include "ddpd/model/window_cost.hpp"

namespace ddpd {

struct Problem {
  std::shared_ptr<const DelayedDynamics> dynamics;
  std::shared_ptr<const WindowCost> stage_cost;
  std::shared_ptr<const WindowCost> terminal_cost;
  int horizon = 0;         // N
  double time_step = 1.0;  // dt, for the t column of outputs
  Matrix initial_history;  // n x (k+1), column j = x_{-j} (newest first); with carried
                           // past controls (ControlHistory) rows n_x.. hold u_{-1-j}
  // The model's own names for outputs: model_state_dim() states and control_dim() controls;
  // empty: x1..xn and u1..um.
  std::vector<std::string> state_names, control_names;
  ControlBounds control_bounds;  // empty: unconstrained
  // Path, terminal and rate constraints (path_constraint.hpp); empty: none, and the solver is
  // plain (box-)Delayed DDP.
  std::vector<Constraint> constraints;

  int state_dim() const { return dynamics->state_dim(); }
  int control_dim() const { return dynamics->control_dim(); }
  int num_delays() const { return dynamics->num_delays(); }

  // Empty string when consistent; otherwise what is wrong.
  std::string Validate() const;
};

// The stage and the terminal cost's scratch (WindowCost::CreateScratch), for one caller thread.
struct CostScratches {
  explicit CostScratches(const Problem& problem)
      : stage(problem.stage_cost->CreateScratch()),
        terminal(problem.terminal_cost->CreateScratch()) {}
  std::unique_ptr<CostScratch> stage, terminal;
};

}  // namespace ddpd
