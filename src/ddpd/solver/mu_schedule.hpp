#pragma once
// Tassa's quadratic schedule on the regularisation mu (algorithm.md): the factor itself grows
// on repeated failures and shrinks on repeated successes; mu below regularization.min is 0.
// One object per solver; the backward passes raise it in place at a failing step when the
// options ask them to (RegularizationOptions::on_failure, backward_pass.hpp).

#include <algorithm>

#include "ddpd/solver/options.hpp"

namespace ddpd {

class MuSchedule {
 public:
  explicit MuSchedule(const RegularizationOptions& options) : options_(&options) {}

  void Start(double mu) {
    mu_ = mu;
    delta_ = 1.0;
  }
  void Set(double mu) { mu_ = mu; }
  double mu() const { return mu_; }
  // Whether mu is beyond regularization.max (the solve then stops).
  bool Exceeded() const { return mu_ > options_->max; }

  void Increase() {
    delta_ = std::max(options_->factor, delta_ * options_->factor);
    mu_ = std::max(options_->min, mu_ * delta_);
  }
  void Decrease() {
    delta_ = std::min(1.0 / options_->factor, delta_ / options_->factor);
    mu_ = mu_ * delta_ < options_->min ? 0.0 : mu_ * delta_;
  }

 private:
  const RegularizationOptions* options_;
  double mu_ = 0, delta_ = 1;
};

}  // namespace ddpd
