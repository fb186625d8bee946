// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A stage or terminal cost written as an expression, as a WindowCost acting on
// block 0 of the window (the current state) and the control, with the exact gradient and
// Hessian (symbolic, compiled into flat Programs like ExpressionDynamics).
//   stage:    L(x_i, u_i, parameters, t)   names: states, controls, parameters, t, pi
//   terminal: L_N(x_N, parameters, t)      no controls
// lag() and delay() are not allowed: a WindowCost here acts on the current state only.
//
// Registers are the caller's (CreateScratch): with a scratch no call allocates; without one a
// call makes temporary registers.
// Time: as for ExpressionDynamics, t is the time of the window's newest state; the plain
// overrides read it from the window (WindowView::time()), ValueAt / DerivativesAt take it.

#include <memory>
#include <string>
#include <vector>

#include "ddpd/expr/parser.hpp"
#include "ddpd/expr/program.hpp"
#include "ddpd/model/delayed_dynamics.hpp"
#include "ddpd/model/window_cost.hpp"

namespace ddpd::expr {

struct CostSpec {
  std::vector<std::string> states;
  std::vector<std::string> controls;  // declared in a terminal cost too (for the message)
  std::vector<NamedValue> parameters;
  std::string expression;
  bool terminal = false;
  int num_delays = 0;  // k of the problem's model (sizes the window's derivative blocks)
  // The past controls the model's window carries (DelayedDynamics::control_history()); empty
  // controls when it carries none. lag(u, l) of a carried control reads state
  // model_states + h at lag l - 1.
  ControlHistory control_history;
  // Most work the compiler may do (Graph budget) before giving up with an ExpressionError.
  long compile_budget = Graph::kDefaultBudget;
};

class ExpressionCost;

// Throws ExpressionError (part kStageCost or kTerminalCost, with the column).
std::shared_ptr<const ExpressionCost> CompileCost(const CostSpec& spec);

class ExpressionCost final : public WindowCost {
 public:
  std::unique_ptr<CostScratch> CreateScratch() const override;
  double Value(const WindowView& w, ConstVectorRef u, CostScratch* scratch) const override;
  void Derivatives(const WindowView& w, ConstVectorRef u, CostDerivatives& out,
                   CostScratch* scratch) const override;
  bool HasStateHessianBlock(int j) const override { return j == 0 && has_state_hessian_; }

  // The same at time t. scratch may be null (temporary registers are made).
  double ValueAt(const WindowView& w, ConstVectorRef u, double t, CostScratch* scratch) const;
  void DerivativesAt(const WindowView& w, ConstVectorRef u, double t, CostDerivatives& out,
                     CostScratch* scratch) const;

  bool uses_time() const { return uses_time_; }

 private:
  friend std::shared_ptr<const ExpressionCost> CompileCost(const CostSpec& spec);
  static std::shared_ptr<const ExpressionCost> Compile(const CostSpec& spec);
  ExpressionCost() = default;
  struct Load {
    int reg, index;
    bool control, time;
  };
  struct Store {
    int reg, row, col;  // row, col in z = (x^0, u); col = -1: gradient entry row
  };
  struct Scratch;
  void LoadInputs(const std::vector<Load>& loads, const WindowView& w, ConstVectorRef u, double t,
                  double* regs) const;

  int n_ = 0, m_ = 0, k_ = 0;
  bool terminal_ = false, uses_time_ = false, has_state_hessian_ = false;
  Program value_, derivatives_;
  std::vector<Load> value_loads_, derivative_loads_;
  std::vector<Store> stores_;
};

}  // namespace ddpd::expr
