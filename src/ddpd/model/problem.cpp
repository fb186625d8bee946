// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/model/problem.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace ddpd {

void CostDerivatives::Resize(int n, int m, int num_blocks) {
  state_gradient.setZero(n, num_blocks);
  control_gradient.setZero(m);
  state_hessian.setZero(n, n * num_blocks);
  cross_hessian.setZero(n, m);
  control_hessian.setZero(m, m);
  pair_hessian.resize(n, 0);
  block_cross_hessian.resize(n, 0);
}

void CostDerivatives::FitCoupling(int n, int m, const CostCoupling& coupling) {
  const Eigen::Index pairs = static_cast<Eigen::Index>(coupling.state_pairs.size()) * n;
  const Eigen::Index blocks = static_cast<Eigen::Index>(coupling.control_blocks.size()) * m;
  if (pair_hessian.rows() != n || pair_hessian.cols() < pairs) pair_hessian.setZero(n, pairs);
  if (block_cross_hessian.rows() != n || block_cross_hessian.cols() < blocks)
    block_cross_hessian.setZero(n, blocks);
}

const CostCoupling& WindowCost::coupling() const {
  static const CostCoupling kNone;
  return kNone;
}

std::string Problem::Validate() const {
  std::ostringstream why;
  if (!dynamics || !stage_cost || !terminal_cost) return "problem has no dynamics or cost";
  if (horizon < 1) why << "horizon must be >= 1, got " << horizon << ". ";
  if (!(time_step > 0)) why << "time step must be > 0. ";
  if (initial_history.rows() != state_dim() || initial_history.cols() != num_delays() + 1)
    why << "initial history must be " << state_dim() << " x " << num_delays() + 1 << ", got "
        << initial_history.rows() << " x " << initial_history.cols() << ". ";
  else if (!initial_history.allFinite())
    why << "initial history is not finite. ";
  why << control_bounds.Validate(control_dim());
  // A cost's declared cross blocks must lie in the window (the passes index by them).
  for (const WindowCost* cost : {stage_cost.get(), terminal_cost.get()}) {
    const CostCoupling& c = cost->coupling();
    for (const auto& [j, l] : c.state_pairs)
      if (!(0 <= j && j < l && l <= num_delays()))
        why << "a cost couples blocks (" << j << ", " << l
            << "), expected 0 <= j < l <= " << num_delays() << ". ";
    for (int j : c.control_blocks)
      if (!(1 <= j && j <= num_delays()))
        why << "a cost couples block " << j << " with u, expected 1.." << num_delays() << ". ";
  }
  for (const Constraint& c : constraints) {
    const bool stage = c.steps != ConstraintSteps::kTerminal;
    const bool terminal = c.steps != ConstraintSteps::kControls;
    if ((stage && !c.stage) || (terminal && !c.terminal))
      why << "constraint '" << c.name << "' lacks its "
          << (stage && !c.stage ? "stage" : "terminal") << " function. ";
    if (c.sign != 1.0 && c.sign != -1.0)
      why << "constraint '" << c.name << "' has sign " << c.sign << ", expected +1 or -1. ";
    for (int j : c.blocks)
      if (j < 0 || j > num_delays())
        why << "constraint '" << c.name << "' reads block " << j << ", expected 0.." << num_delays()
            << ". ";
    if (!std::is_sorted(c.blocks.begin(), c.blocks.end()) ||
        std::adjacent_find(c.blocks.begin(), c.blocks.end()) != c.blocks.end())
      why << "constraint '" << c.name << "' lists its blocks unsorted or twice. ";
    if (!c.hard() && !(c.soft_weight > 0 && std::isfinite(c.soft_weight)))
      why << "soft constraint '" << c.name << "' needs a weight > 0. ";
  }
  return why.str();
}

}  // namespace ddpd
