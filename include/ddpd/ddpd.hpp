// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Everything a program that embeds ddpd's solver needs (target ddpd::core): the model and cost
// interfaces over the delay window, the problem, the solver with its options, summary and
// policy, the feedback law, the built-in building blocks (Euler discretisation of a continuous
// delayed model, the quadratic window cost) and the expression model. Loading a YAML problem is
// in ddpd/config/load_problem.hpp (target ddpd::config). docs/library.md is the guide.

#include "ddpd/core/window.hpp"
#include "ddpd/expr/expression_cost.hpp"
#include "ddpd/expr/expression_dynamics.hpp"
#include "ddpd/model/continuous_delayed_model.hpp"
#include "ddpd/model/control_bounds.hpp"
#include "ddpd/model/delayed_dynamics.hpp"
#include "ddpd/model/problem.hpp"
#include "ddpd/model/window_cost.hpp"
#include "ddpd/models/euler_discretization.hpp"
#include "ddpd/models/quadratic_window_cost.hpp"
#include "ddpd/solver/feedback_law.hpp"
#include "ddpd/solver/options.hpp"
#include "ddpd/solver/solver.hpp"
#include "ddpd/solver/summary.hpp"
#include "ddpd/solver/trajectory.hpp"
#include "ddpd/version.hpp"
