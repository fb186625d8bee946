// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Delayed dynamics written as expressions: a DelayedDynamics compiled from a
// ModelSpec, with exact first and second derivatives (symbolic differentiation of the parsed
// DAG, then one flat Program each for f, f_z and lambda . f_zz).
//
// Kinds and discretisations (block l of the window is x_{i-l}; t_i is the time of step i):
//   discrete:  equations give x_{i+1}[s] = E_s(window, u, t_i); lag(s, l) is x_{i-l}[s], the
//              bare name s is lag(s, 0). delay() is not allowed (no dt).
//   ode euler: equations give dx/dt = F(x(t), x(t - tau_1), ..., u, t);
//              x_{i+1} = x_i + dt F(x_i, x_{i-l_1}, ..., u_i, t_i), l = round(tau / dt).
//   ode rk4:   the classical RK4 step with u_i held over the step:
//                k1 = F(x_i,             D(0),   u_i, t_i)
//                k2 = F(x_i + dt/2 k1,   D(1/2), u_i, t_i + dt/2)
//                k3 = F(x_i + dt/2 k2,   D(1/2), u_i, t_i + dt/2)
//                k4 = F(x_i + dt k3,     D(1),   u_i, t_i + dt)
//                x_{i+1} = x_i + dt/6 (k1 + 2 k2 + 2 k3 + k4)
//              A delayed argument x_s(t - l dt) with l >= 1 at the stage time t_i + theta dt is
//              the linear interpolation between the neighbouring grid states,
//                D(theta) = (1 - theta) x_{i-l}[s] + theta x_{i-l+1}[s]
//              (theta = 0: x_{i-l}; 1/2: the mean of x_{i-l} and x_{i-l+1}; 1: x_{i-l+1}), so
//              both lags l and l - 1 are active. A lag of 0 (delay(s, 0), lag(s, 0)) is the
//              stage state itself, as the bare name. The derivatives are those of this
//              discrete map (chain rule through the four stages, exact).
// Input delays: lag(u, l) / delay(u, tau) of a control is u_{i-l}; with rk4 it is held over
//   the step (u_{i-l} at every stage). The discrete map over (x, u_{i-1}, ...) is built first,
//   then each control read with a lag l >= 1 is carried in the state (ControlHistory): its
//   past values u_{i-l} become the state p_h (index n_x + h) at lag l - 1, and f gets the row
//   p_h next = u_i. state_dim() = n_x + H.
//   ode implicit_euler, trapezoidal: an implicit step solved by Newton (implicit_dynamics.hpp).
// Delays between slots: a constant delay of s = l + theta steps (0 < theta < 1; whole ones
//   within kDelayStepTolerance are their slot) reads the constant-weight interpolation of the
//   slots around it, linear (1 - theta) X_l + theta X_{l+1} or cubic (Catmull-Rom Hermite,
//   one-sided slope at lag 0), ModelSpec::delay_interpolation. A delay that varies (its tau
//   depends on states, controls or t) needs max_delay: s = clamp(tau / dt, 0, L),
//   L = ceil(max_delay / dt), and the value is sum_l K(s - l) X_l over slots 0..L (linear)
//   or 0..L+1 (cubic), K the hat or the Catmull-Rom kernel; its derivatives include those
//   through s (one-sided at the kernels' knots, see graph.cpp). Past controls interpolate
//   the same way. With rk4 each slot X_l (l >= 1) is itself interpolated at the stage time
//   as above, X_0 is the stage state, and tau is evaluated with the stage's states.
// Active blocks: exactly the lags the discrete map depends on (for ode always including 0,
// since x_i is added); k is the largest (at least ModelSpec::min_window and the longest carried
// lag - 1). A discrete map that depends on no state gets {0}.
//
// Time: t in an equation is t_i, the time of the window's newest state (WindowView::time(),
// i dt in the solver's trajectories); the *At methods take it explicitly.

#include <memory>
#include <string>
#include <vector>

#include "ddpd/expr/parser.hpp"
#include "ddpd/expr/program.hpp"
#include "ddpd/model/delayed_dynamics.hpp"

namespace ddpd::expr {

struct Equation {
  std::string state;  // the state this equation defines
  std::string text;   // the expression
};

struct ModelSpec {
  enum class Kind { kDiscrete, kOde };
  enum class Method { kEuler, kRk4, kImplicitEuler, kTrapezoidal };
  enum class Interpolation { kLinear, kCubic };
  Kind kind = Kind::kDiscrete;
  Method method = Method::kEuler;  // ode only
  // kImplicitEuler, kTrapezoidal: Newton's stop |dy|_inf <= tol (1 + |y|_inf), and its limit.
  double newton_tolerance = 1e-10;
  int newton_max_iterations = 20;
  double dt = 0;  // ode: the step (> 0), also the unit of delay(); discrete: unused
  std::vector<std::string> states;
  std::vector<std::string> controls;
  std::vector<NamedValue> parameters;  // constants; the caller overrides values before compiling
  std::vector<Equation> equations;     // one per state, any order
  // A delay between window slots (fractional or varying) reads this interpolation of them.
  Interpolation delay_interpolation = Interpolation::kLinear;
  // Seconds (ode) or steps (discrete); > 0 allows delays that vary (depend on t, states,
  // controls) and sizes the window for them; 0: every delay must be constant.
  double max_delay = 0;
  // Past controls the window must carry whatever f reads (for costs that read them): per
  // control (size m, or empty for none), the least lag in steps to carry (0: none).
  std::vector<int> control_history_lags;
  // The least window k (for costs that read older states than f does).
  int min_window = 0;
  // Most work the compiler may do (Graph budget) before giving up with an ExpressionError.
  long compile_budget = Graph::kDefaultBudget;
};

class ExpressionDynamics;
class ImplicitDynamics;

// Compiles spec; throws ExpressionError with every issue found (names, each equation's first
// error, missing and unknown equations).
std::shared_ptr<const ExpressionDynamics> CompileModel(const ModelSpec& spec);

class ExpressionDynamics final : public DelayedDynamics {
 public:
  int state_dim() const override { return n_; }
  int control_dim() const override { return m_; }
  int num_delays() const override { return k_; }
  const std::vector<int>& active_blocks() const override { return active_; }
  std::unique_ptr<ModelScratch> CreateScratch() const override;

  void Next(const WindowView& w, ConstVectorRef u, VectorRef next,
            ModelScratch* scratch) const override;
  void Jacobian(const WindowView& w, ConstVectorRef u, MatrixRef jacobian,
                ModelScratch* scratch) const override;
  void HessianContraction(const WindowView& w, ConstVectorRef u, ConstVectorRef lambda,
                          MatrixRef hessian, ModelScratch* scratch) const override;

  // The same at time t (t_i of the step). scratch may be null (a temporary one is made).
  void NextAt(const WindowView& w, ConstVectorRef u, double t, VectorRef next,
              ModelScratch* scratch) const;
  void JacobianAt(const WindowView& w, ConstVectorRef u, double t, MatrixRef jacobian,
                  ModelScratch* scratch) const;
  void HessianContractionAt(const WindowView& w, ConstVectorRef u, double t, ConstVectorRef lambda,
                            MatrixRef hessian, ModelScratch* scratch) const;

  // Past controls f reads (dead time), carried as states n_x.. (see ControlHistory).
  const ControlHistory* control_history() const override { return history_.get(); }

  // Delays that vary: each is clamped to [0, max_delay]. CountClampedDelays adds 1 to
  // counts[d] for each varying delay d whose raw value at this step (the grid point t_i) is
  // outside (or NaN); ClampedDelayWarnings counts along a trajectory (states n x (N + 1 + k),
  // column c the time c - k; controls m x N) and says which delays were clamped how often.
  int num_varying_delays() const { return static_cast<int>(varying_.size()); }
  void CountClampedDelays(const WindowView& w, ConstVectorRef u, double t, int* counts,
                          ModelScratch* scratch) const;
  std::vector<std::string> ClampedDelayWarnings(const Matrix& states, const Matrix& controls,
                                                double dt) const;

  bool uses_time() const { return uses_time_; }
  double explicit_euler_step() const override { return euler_dt_; }  // ode with integrator euler
  // Sizes of the compiled programs (instructions), for benchmarks and reports.
  int next_instructions() const { return next_.program.num_instructions(); }
  int jacobian_instructions() const { return jacobian_.program.num_instructions(); }
  int hessian_instructions() const { return hessian_.program.num_instructions(); }

 private:
  friend std::shared_ptr<const ExpressionDynamics> CompileModel(const ModelSpec& spec);
  static std::shared_ptr<const ExpressionDynamics> Compile(const ModelSpec& spec);
  ExpressionDynamics() = default;

  // Where a program input comes from.
  struct Input {
    enum class Source { kState, kControl, kTime, kLambda } source;
    int reg, index, lag;
  };
  // An output register and where it goes (row, col of a matrix, or index of a vector).
  struct Store {
    int reg, row, col;
  };
  struct Compiled {
    Program program;
    std::vector<Input> loads;
    std::vector<Store> stores;
  };
  struct Scratch;
  // scratch, or when it is null a new one kept in `temporary`.
  Scratch& ScratchOf(ModelScratch* scratch, std::unique_ptr<ModelScratch>& temporary) const;
  void LoadInputs(const Compiled& c, const WindowView& w, ConstVectorRef u, double t,
                  const double* lambda, double* regs) const;

  int n_ = 0, m_ = 0, k_ = 0;
  double euler_dt_ = 0;
  std::vector<int> active_;
  std::unique_ptr<const ControlHistory> history_;
  bool uses_time_ = false;
  Compiled next_, jacobian_, hessian_;
  std::shared_ptr<const ImplicitDynamics> implicit_;  // set: an implicit step does the work
  Compiled delays_;                                   // the raw varying delays, in steps
  std::vector<std::string> varying_;                  // their texts, for the warnings
  int max_delay_steps_ = 0;
};

}  // namespace ddpd::expr
