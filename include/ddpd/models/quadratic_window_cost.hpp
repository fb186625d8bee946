// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Quadratic cost over the delay window (paper Section IV, with an optional target x*):
//   history window: L = 1/2 sum_{j=0}^{k} (x^j - x*)^T P (x^j - x*) + 1/2 u^T R u
//   current window: L = 1/2 (x^0 - x*)^T P (x^0 - x*) + 1/2 u^T R u
// The terminal cost is the same form with P = terminal weight and no control term.
// A history window over a delay between slots, tau = (l + theta) dt with 0 < theta < 1, covers
// blocks 0..l fully and block l + 1 with weight theta (the part of that step inside the delay):
// so J is continuous in tau, and at theta -> 0 or 1 it is the whole-delay cost of k = l or l + 1.

#include "ddpd/core/enum_names.hpp"
#include "ddpd/model/window_cost.hpp"

namespace ddpd {

enum class CostWindow { kHistory, kCurrent };
inline constexpr EnumName<CostWindow> kCostWindowNames[] = {{CostWindow::kHistory, "history"},
                                                            {CostWindow::kCurrent, "current"}};

class QuadraticWindowCost final : public WindowCost {
 public:
  // state_weight n x n (symmetric PSD), control_weight m x m (may be 0 x 0 for a terminal cost).
  QuadraticWindowCost(Matrix state_weight, Matrix control_weight, Vector target, CostWindow window,
                      int num_delays);
  // The history window of a fractional delay of history_steps = tau / dt steps (not whole,
  // floor + 1 <= num_delays, the model's window); the current window ignores it.
  QuadraticWindowCost(Matrix state_weight, Matrix control_weight, Vector target, CostWindow window,
                      int num_delays, double history_steps);

  double Value(const WindowView& w, ConstVectorRef u, CostScratch* scratch) const override;
  void Derivatives(const WindowView& w, ConstVectorRef u, CostDerivatives& out,
                   CostScratch* scratch) const override;
  bool HasStateHessianBlock(int j) const override;

 private:
  // The last block of weight 1; a fractional history also weighs block last_block() + 1 by
  // partial_weight_ (0: none).
  int last_block() const { return window_ == CostWindow::kHistory ? full_blocks_ : 0; }
  bool has_partial_block() const { return window_ == CostWindow::kHistory && partial_weight_ > 0; }
  template <typename V>
  double HalfStateForm(const V& x) const;

  Matrix state_weight_;
  Matrix control_weight_;
  Vector target_;
  Vector weighted_target_;  // P x*
  bool state_weight_is_diagonal_ = false;
  Vector state_weight_diagonal_;
  CostWindow window_;
  int num_delays_;
  int full_blocks_;            // = num_delays_ unless the history is fractional
  double partial_weight_ = 0;  // theta of a fractional history
};

}  // namespace ddpd
