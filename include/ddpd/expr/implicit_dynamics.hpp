// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// An ode expression model discretised by an implicit step: the next state y = x_{i+1} solves
// g(y, z) = 0 for the window and control z, with
//   implicit_euler:  g = y - x_i - dt F(y, D, u_i, t_i + dt)
//   trapezoidal:     g = y - x_i - dt/2 (F(x_i, D0, u_i, t_i) + F(y, D, u_i, t_i + dt))
// A delayed argument x_s(t - l dt) read at t_i + dt is x_{i+1-l}[s]: the window state of lag
// l - 1 for l >= 1 (D), and y itself for l = 0; read at t_i (D0) it is x_{i-l}[s] as for euler.
//
// Newton's method solves g = 0 from the explicit Euler predictor x_i + dt F(x_i, D, u_i, t_i + dt)
// (F as in g with x_i for y, so that it reads no window block g does not):
// y <- y - g_y^{-1} g (an LU factorisation with partial pivoting of the n x n g_y), until
// |dy|_inf <= tolerance (1 + |y|_inf), within max_iterations. A step that does not converge,
// meets a singular g_y or a value that is not finite gives a next state of NaN: the solver's
// rollouts and the simulator reject a step that is not finite, so such a step is never kept.
//
// Derivatives are those of the exact implicit map y(z) (implicit function theorem), at the
// converged y:
//   f_z = -g_y^{-1} g_z
//   lambda . f_zz = -(mu . g_zz + mu . g_zy f_z + f_z^T mu . g_yz + f_z^T mu . g_yy f_z),
//   mu = g_y^{-T} lambda
// (differentiate g(y(z), z) = 0 twice, contract with mu: mu^T g_y y_zz = lambda . y_zz).
// g, g_y, g_z and mu . g_ww (w = (y, z)) are compiled Programs from the same parsed graph as the
// explicit integrators; evaluating allocates nothing (workspaces live in the model's scratch).

#include <memory>
#include <vector>

#include "ddpd/expr/expression_dynamics.hpp"

namespace ddpd::expr {

class ImplicitDynamics final : public DelayedDynamics {
 public:
  // spec.method is kImplicitEuler or kTrapezoidal; rhs[s] is dx_s/dt parsed into g over
  // symbols. Throws ExpressionError for what an implicit step does not take (lags of
  // controls, delays that vary) and for a Newton tolerance or iteration limit out of range.
  static std::shared_ptr<const ImplicitDynamics> Compile(const ModelSpec& spec, Graph& g,
                                                         SymbolTable& symbols,
                                                         const std::vector<int>& rhs);

  int state_dim() const override { return n_; }
  int control_dim() const override { return m_; }
  int num_delays() const override { return k_; }
  const std::vector<int>& active_blocks() const override { return active_; }
  std::unique_ptr<ModelScratch> CreateScratch() const override;

  void Next(const WindowView& w, ConstVectorRef u, VectorRef next,
            ModelScratch* scratch) const override {
    NextAt(w, u, w.time(), next, scratch);
  }
  void Jacobian(const WindowView& w, ConstVectorRef u, MatrixRef jacobian,
                ModelScratch* scratch) const override {
    JacobianAt(w, u, w.time(), jacobian, scratch);
  }
  void HessianContraction(const WindowView& w, ConstVectorRef u, ConstVectorRef lambda,
                          MatrixRef hessian, ModelScratch* scratch) const override {
    HessianContractionAt(w, u, w.time(), lambda, hessian, scratch);
  }

  // t is t_i, the time of the window's newest state. Where Newton fails every output is NaN.
  void NextAt(const WindowView& w, ConstVectorRef u, double t, VectorRef next,
              ModelScratch* scratch) const;
  void JacobianAt(const WindowView& w, ConstVectorRef u, double t, MatrixRef jacobian,
                  ModelScratch* scratch) const;
  void HessianContractionAt(const WindowView& w, ConstVectorRef u, double t, ConstVectorRef lambda,
                            MatrixRef hessian, ModelScratch* scratch) const;

  bool uses_time() const { return uses_time_; }
  double newton_tolerance() const { return tolerance_; }
  int newton_max_iterations() const { return max_iterations_; }
  // Newton iterations of the last step evaluated with scratch (-1: it failed).
  static int LastIterations(const ModelScratch& scratch);

 private:
  ImplicitDynamics() = default;
  struct Input {
    enum class Source { kState, kControl, kTime, kNext, kMu } source;
    int reg, index, lag;
  };
  struct Store {
    int reg, row, col;
  };
  struct Compiled {
    Program program;
    std::vector<Input> loads;
    std::vector<Store> stores;
  };
  struct Scratch;
  Scratch& ScratchOf(ModelScratch* scratch, std::unique_ptr<ModelScratch>& temporary) const;
  void Load(const Compiled& c, const WindowView& w, ConstVectorRef u, double t, Scratch& s,
            double* regs) const;
  // Newton from the predictor; on success s.y is the next state and s.lu the factorised g_y
  // there (refactorised at the converged y when at_solution).
  bool Solve(const WindowView& w, ConstVectorRef u, double t, Scratch& s, bool at_solution) const;
  bool EvaluateResidual(const WindowView& w, ConstVectorRef u, double t, Scratch& s) const;
  // f_z into s.yz (n x nz); needs Solve(..., true).
  void SolveSensitivity(const WindowView& w, ConstVectorRef u, double t, Scratch& s) const;

  int n_ = 0, m_ = 0, k_ = 0, nz_ = 0;
  std::vector<int> active_;
  bool uses_time_ = false;
  double tolerance_ = 0;
  int max_iterations_ = 0;
  Compiled predictor_;  // x_i + dt F(x_i, D, u_i, t_i + dt), by row
  Compiled residual_;   // g (column 0, row) and g_y (row, 1 + column)
  Compiled gz_;         // g_z (row, column)
  Compiled hessian_;    // mu . g_ww, w = (y, z): entries row <= column
};

}  // namespace ddpd::expr
