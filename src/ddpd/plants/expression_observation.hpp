// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// An observation written as expressions of the plant's current state (the expression language
// of expr/parser.hpp, no controls, no lags, no t):
//   y_i = expressions[i](x),   H = dy/dx (exact symbolic derivatives, compiled once)
// e.g. for the cart-pole [0.5*x, 0.9*sin(theta), -0.9*cos(theta)]. The rest value is y at the
// plant's rest state. Evaluation runs compiled programs on the caller's registers
// (CreateScratch): no allocation with a scratch.

#include <memory>
#include <string>
#include <vector>

#include "ddpd/expr/program.hpp"
#include "ddpd/plants/observation.hpp"

namespace ddpd {

class ExpressionObservation final : public Observation {
 public:
  // Throws expr::ExpressionError (issues of Part::kEquation with index = the expression's
  // position) when a name is unknown or an expression does not parse; std::invalid_argument
  // when the rest value is not finite or the sizes disagree.
  ExpressionObservation(std::vector<std::string> state_names, std::vector<std::string> expressions,
                        const Vector& rest_state);
  std::string name() const override { return "expressions"; }
  int plant_state_dim() const override { return static_cast<int>(state_names_.size()); }
  int dim() const override { return static_cast<int>(expressions_.size()); }
  std::unique_ptr<ObservationScratch> CreateScratch() const override;
  void Map(ConstVectorRef x, VectorRef y, ObservationScratch* scratch) const override;
  void Jacobian(ConstVectorRef x, MatrixRef jacobian, ObservationScratch* scratch) const override;
  Vector RestValue() const override { return rest_; }
  const std::vector<std::string>& expressions() const { return expressions_; }
  const std::vector<std::string>& state_names() const { return state_names_; }

 private:
  struct Load {
    int reg, state;
  };
  struct Store {
    int reg, row, col;
  };
  struct Scratch;
  // Runs program on x in regs (of that program).
  void Run(const expr::Program& program, const std::vector<Load>& loads, ConstVectorRef x,
           double* regs) const;

  std::vector<std::string> state_names_, expressions_;
  expr::Program value_, jacobian_;
  std::vector<Load> value_loads_, jacobian_loads_;
  std::vector<Store> jacobian_stores_;
  Vector rest_;
};

}  // namespace ddpd
