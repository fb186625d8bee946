// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Quadratic cost over the delay window (paper Section IV, with an optional target x*):
//   history window: L = 1/2 sum_{j=0}^{k} (x^j - x*)^T P (x^j - x*) + 1/2 u^T R u
//   current window: L = 1/2 (x^0 - x*)^T P (x^0 - x*) + 1/2 u^T R u
// The terminal cost is the same form with P = terminal weight and no control term.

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

  double Value(const WindowView& w, ConstVectorRef u, CostScratch* scratch) const override;
  void Derivatives(const WindowView& w, ConstVectorRef u, CostDerivatives& out,
                   CostScratch* scratch) const override;
  bool HasStateHessianBlock(int j) const override;

 private:
  int last_block() const { return window_ == CostWindow::kHistory ? num_delays_ : 0; }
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
};

}  // namespace ddpd
