// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/solver/line_search.hpp"

#include <utility>

namespace ddpd {

LineSearch::LineSearch(const Problem& problem, const LineSearchOptions& options)
    : problem_(&problem), options_(&options), candidate_(problem), expansion_(problem) {}

void LineSearch::SetHistory(const Matrix& initial_history) {
  candidate_.SetHistory(initial_history);
  expansion_.SetHistory(initial_history);
}

bool LineSearch::Run(const Trajectory& nominal, const Policy& policy,
                     const ExpectedReduction& expected, RolloutWorkspace& workspace,
                     IterationRecord& record) {
  const bool fixed_step = options_->type == LineSearchType::kFixed;
  // The one fixed step, or the list in order.
  const double* first = fixed_step ? &options_->alpha : options_->alphas.data();
  const double* last = fixed_step ? first + 1 : first + options_->alphas.size();
  for (const double* step = first; step != last; ++step) {
    const double alpha = *step;
    ++record.line_search_trials;
    if (!RolloutClosedLoop(*problem_, nominal, policy, alpha, candidate_, workspace)) continue;
    const double actual = nominal.cost - candidate_.cost;
    const double predicted = expected.At(alpha);
    // A non-positive prediction happens only at rounding level: then require a decrease.
    const double ratio = predicted > 0 ? actual / predicted : (actual > 0 ? 1.0 : -1.0);
    if (fixed_step || ratio > options_->min_reduction_ratio) {
      record.accepted = true;
      record.alpha = alpha;
      record.actual_reduction = actual;
      record.expected_reduction = predicted;
      if (!fixed_step && alpha == 1.0)  // the full step only
        ExpandStep(nominal, policy, expected, workspace, record);
      return true;
    }
  }
  return false;
}

// Only inside the box: not while a control of the nominal sits at a bound, and no doubled step
// that clamps more controls than the full step does. The box step is solved for alpha = 1 only,
// and a longer step pushed onto a bound lands the next iterations in backtracking or another
// optimum (measured on the paper CSTR: with only the first rule, |u| <= 0.5 ended at 3x the cost
// for max_alpha = 8 and the asymmetric box at 2.9x for max_alpha = 2). So bounds that never bind
// change nothing, as for the Gauss-Newton fallback. candidate_ always holds the best step so far.
void LineSearch::ExpandStep(const Trajectory& nominal, const Policy& policy,
                            const ExpectedReduction& expected, RolloutWorkspace& workspace,
                            IterationRecord& record) {
  const ControlBounds& bounds = problem_->control_bounds;
  if (bounds.active() && bounds.CountActive(nominal.controls) > 0) return;
  const int clamped = bounds.active() ? bounds.CountActive(candidate_.controls) : 0;
  for (double alpha = 2 * record.alpha; alpha <= options_->max_alpha; alpha *= 2) {
    ++record.line_search_trials;
    if (!RolloutClosedLoop(*problem_, nominal, policy, alpha, expansion_, workspace)) return;
    if (!(expansion_.cost < candidate_.cost)) return;
    if (bounds.active() && bounds.CountActive(expansion_.controls) > clamped) return;
    std::swap(candidate_, expansion_);
    record.alpha = alpha;
    record.actual_reduction = nominal.cost - candidate_.cost;
    record.expected_reduction = expected.At(alpha);
  }
}

}  // namespace ddpd
