// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/sim/time_origin.hpp"

#include <cmath>

namespace ddpd {
namespace {

// The window at the absolute time of its step.
class Shift {
 public:
  Shift(std::shared_ptr<const TimeOrigin> origin, double dt)
      : origin_(std::move(origin)), dt_(dt) {}
  WindowView operator()(const WindowView& w) const {
    const double i = std::nearbyint(w.time() / dt_);
    return WindowView(w.block(0).data(), w.state_dim(), w.num_delays(),
                      (i + static_cast<double>(origin_->step)) * dt_);
  }

 private:
  std::shared_ptr<const TimeOrigin> origin_;
  double dt_;
};

class ShiftedDynamics final : public DelayedDynamics {
 public:
  ShiftedDynamics(std::shared_ptr<const DelayedDynamics> inner, Shift shift)
      : inner_(std::move(inner)), shift_(std::move(shift)) {}
  int state_dim() const override { return inner_->state_dim(); }
  int control_dim() const override { return inner_->control_dim(); }
  int num_delays() const override { return inner_->num_delays(); }
  const std::vector<int>& active_blocks() const override { return inner_->active_blocks(); }
  std::unique_ptr<ModelScratch> CreateScratch() const override { return inner_->CreateScratch(); }
  void Next(const WindowView& w, ConstVectorRef u, VectorRef next,
            ModelScratch* scratch) const override {
    inner_->Next(shift_(w), u, next, scratch);
  }
  void Jacobian(const WindowView& w, ConstVectorRef u, MatrixRef jacobian,
                ModelScratch* scratch) const override {
    inner_->Jacobian(shift_(w), u, jacobian, scratch);
  }
  void HessianContraction(const WindowView& w, ConstVectorRef u, ConstVectorRef lambda,
                          MatrixRef hessian, ModelScratch* scratch) const override {
    inner_->HessianContraction(shift_(w), u, lambda, hessian, scratch);
  }

 private:
  std::shared_ptr<const DelayedDynamics> inner_;
  Shift shift_;
};

class ShiftedCost final : public WindowCost {
 public:
  ShiftedCost(std::shared_ptr<const WindowCost> inner, Shift shift)
      : inner_(std::move(inner)), shift_(std::move(shift)) {}
  std::unique_ptr<CostScratch> CreateScratch() const override { return inner_->CreateScratch(); }
  double Value(const WindowView& w, ConstVectorRef u, CostScratch* scratch) const override {
    return inner_->Value(shift_(w), u, scratch);
  }
  void Derivatives(const WindowView& w, ConstVectorRef u, CostDerivatives& out,
                   CostScratch* scratch) const override {
    inner_->Derivatives(shift_(w), u, out, scratch);
  }
  bool HasStateHessianBlock(int j) const override { return inner_->HasStateHessianBlock(j); }
  const CostCoupling& coupling() const override { return inner_->coupling(); }

 private:
  std::shared_ptr<const WindowCost> inner_;
  Shift shift_;
};

}  // namespace

Problem ShiftedInTime(const Problem& problem, std::shared_ptr<const TimeOrigin> origin) {
  Problem shifted = problem;
  const Shift shift(std::move(origin), problem.time_step);
  shifted.dynamics = std::make_shared<ShiftedDynamics>(problem.dynamics, shift);
  shifted.stage_cost = std::make_shared<ShiftedCost>(problem.stage_cost, shift);
  shifted.terminal_cost = std::make_shared<ShiftedCost>(problem.terminal_cost, shift);
  for (Constraint& c : shifted.constraints) {  // a constraint may read t as a cost may
    if (c.stage) c.stage = std::make_shared<ShiftedCost>(c.stage, shift);
    if (c.terminal) c.terminal = std::make_shared<ShiftedCost>(c.terminal, shift);
  }
  return shifted;
}

}  // namespace ddpd
