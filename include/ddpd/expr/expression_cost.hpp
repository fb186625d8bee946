// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A stage or terminal cost written as an expression, as a WindowCost on the window and the
// control, with the exact gradient and Hessian (symbolic, compiled into flat Programs like
// ExpressionDynamics).
//   stage:    L(w_i, u_i, parameters, t)   names: states, controls, parameters, t, pi
//   terminal: L_N(w_N, parameters, t)      no controls
// lag(s, l) of a state is block l of the window (x_{i-l}[s]); delay(s, seconds) the same with
// l = seconds / dt (needs dt > 0). lag(u, l), l >= 1, of a control reads the past control the
// model's window carries (ControlHistory: state model_states + h at lag l - 1); a control lag
// the model does not carry, and a lag beyond the window k, are errors naming the column.
// A cost without lags acts on block 0 alone and is separable (as before); one whose terms
// read several blocks declares them in coupling(), and its derivatives fill those blocks too.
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
  double dt = 0;       // > 0: delay(name, seconds) is allowed (lag = seconds / dt)
  // The model's kind for messages: false for a built-in model (its window cannot be deepened
  // for a cost, and it carries no past controls).
  bool model_is_expression = false;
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

// The longest lags the cost expressions `texts` read, in the names of an expression model
// (states, controls, parameters and dt as in spec), for a model to carry before it is compiled
// (ModelSpec::min_window, control_history_lags). An expression that does not parse adds nothing:
// compiling the cost reports it.
struct CostLags {
  int state_window = 0;           // the longest state lag (and control lag - 1)
  std::vector<int> control_lags;  // per control, the longest lag read (0: none); size m
};
CostLags ScanCostLags(const std::vector<std::string>& texts, const std::vector<std::string>& states,
                      const std::vector<std::string>& controls,
                      const std::vector<NamedValue>& parameters, double dt);

class ExpressionCost final : public WindowCost {
 public:
  std::unique_ptr<CostScratch> CreateScratch() const override;
  double Value(const WindowView& w, ConstVectorRef u, CostScratch* scratch) const override;
  void Derivatives(const WindowView& w, ConstVectorRef u, CostDerivatives& out,
                   CostScratch* scratch) const override;
  bool HasStateHessianBlock(int j) const override {
    return j >= 0 && j < static_cast<int>(hessian_blocks_.size()) && hessian_blocks_[j];
  }
  const CostCoupling& coupling() const override { return coupling_; }

  // The same at time t. scratch may be null (temporary registers are made).
  double ValueAt(const WindowView& w, ConstVectorRef u, double t, CostScratch* scratch) const;
  void DerivativesAt(const WindowView& w, ConstVectorRef u, double t, CostDerivatives& out,
                     CostScratch* scratch) const;

  bool uses_time() const { return uses_time_; }
  // The window blocks whose states the expression's gradient can be nonzero in (sorted), and
  // whether it can be nonzero in u: what a constraint's gradient outer product couples.
  const std::vector<int>& gradient_blocks() const { return gradient_blocks_; }
  bool reads_controls() const { return reads_controls_; }

 private:
  friend std::shared_ptr<const ExpressionCost> CompileCost(const CostSpec& spec);
  static std::shared_ptr<const ExpressionCost> Compile(const CostSpec& spec);
  ExpressionCost() = default;
  struct Load {
    int reg, index;
    bool control, time;
    int block;  // of a state
  };
  struct Store {
    int reg, row, col;  // row, col in z = (x^0, u); col = -1: gradient entry row
  };
  // An entry outside (x^0, u), of a cost with lags: matrix (LagTarget) at (row, col), and at
  // (mirror_row, mirror_col) too when mirror_row >= 0.
  enum class LagTarget { kStateGradient, kStateHessian, kPairHessian, kBlockCrossHessian };
  struct LagStore {
    int reg;
    LagTarget target;
    int row, col, mirror_row, mirror_col;
  };
  struct Scratch;
  void LoadInputs(const std::vector<Load>& loads, const WindowView& w, ConstVectorRef u, double t,
                  double* regs) const;

  int n_ = 0, m_ = 0, k_ = 0;
  bool terminal_ = false, uses_time_ = false, reads_controls_ = false;
  std::vector<int> gradient_blocks_;
  std::vector<char> hessian_blocks_;  // per block j: d2L/dx^j dx^j can be nonzero
  CostCoupling coupling_;
  Program value_, derivatives_;
  std::vector<Load> value_loads_, derivative_loads_;
  std::vector<Store> stores_;
  std::vector<LagStore> lag_stores_;
};

}  // namespace ddpd::expr
