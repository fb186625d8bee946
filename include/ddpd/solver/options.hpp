// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Solver options: a plain struct with in-class defaults; IsValid names the field, its value
// and the rule it breaks. Each stopping rule is documented where it is tested (solver.cpp).

#include <string>
#include <vector>

#include "ddpd/core/enum_names.hpp"

namespace ddpd {

enum class Method { kDdp, kIlqr };           // ddp: with V'_0 . f_zz terms
enum class Backend { kStructured, kDense };  // dense: augmented-state reference
enum class RegularizationType { kState, kControl, kNone };
enum class LineSearchType { kBacktracking, kFixed };
// What full DDP does when its regularised Q~_uu is not positive definite at the current mu:
// never: raise mu and redo the pass (docs/algorithm.md); always: first redo the pass once at the
// same mu without the V'_0 . f_zz terms (a Gauss-Newton, i.e. iLQR, step) and raise mu only if
// that fails too; auto: as always while some control of the nominal trajectory is at a bound,
// as never otherwise (so bounds that never bind change nothing). Measured on the paper CSTR
// with |u| <= 0.5: clamped controls leave the free block indefinite unless mu ~ 1e5, where the
// steps are too short to converge in 100 iterations (docs/performance.md, "Control limits").
enum class GaussNewtonFallback { kAuto, kAlways, kNever };

struct RegularizationOptions {
  RegularizationType type = RegularizationType::kState;
  double initial = 1.0;  // mu_0
  // Delta_0 of Tassa's quadratic schedule, at least kMinFactor: closer to 1 mu barely moves
  // between restarts (1 + 2e-16 never reached max), and the restart bound ends the solve first.
  double factor = 1.6;
  double min = 1e-6;  // below this mu is set to 0
  double max = 1e10;  // above this the solve stops (status stalled)
  GaussNewtonFallback gauss_newton_fallback = GaussNewtonFallback::kAuto;

  static constexpr double kMinFactor = 1.01;
  // Backward passes restarted with a larger mu within one iteration, at most; then the solve
  // stops (stalled, restart_limit). From mu = min = 1e-6 to max = 1e10 takes ~86 restarts at
  // factor 1.01 and 11 at the default 1.6 (mu's factor itself grows on every restart).
  static constexpr int kMaxRestarts = 200;
};

struct LineSearchOptions {
  LineSearchType type = LineSearchType::kBacktracking;
  std::vector<double> alphas = DefaultAlphas();  // tried in order (backtracking)
  double min_reduction_ratio = 0.0;              // accept when actual / expected reduction > this
  double alpha = 0.4;                            // step used by type fixed
  // Expansion (backtracking only): after the full step alpha = 1 is accepted, 2, 4, ... up to
  // max_alpha are tried while each lowers the cost further, judged by the cost alone (the
  // quadratic model often predicts less than they gain). 1 turns it off. The rules with bounds
  // are at LineSearch::ExpandStep. Why: on the CSTR, mu must stay at 1e2-2e4 for full DDP's
  // Q~_uu to be positive definite, and the steps it leaves are shorter than the model allows
  // (docs/performance.md, "Fewer backward passes": 453 -> 259 passes on twelve cases, every J
  // kept).
  double max_alpha = 4.0;

  static std::vector<double> DefaultAlphas();  // 10^linspace(0, -3, 11)
};

// The augmented-Lagrangian outer loop for Problem::constraints (unused without them); the rules
// are in docs/algorithm.md, "Constraints". Each outer iteration solves the inner (box-)DDP
// problem on J plus the constraints' augmented terms, warm-started from the last controls, then
// moves every multiplier to its first-order estimate and raises the penalty of each hard
// constraint whose largest violation did not fall to at most violation_ratio of its previous one.
struct ConstraintOptions {
  double tolerance = 1e-6;  // the largest violation accepted, in the constraint's own units
  // rho_0 of every constraint. Measured on the paper CSTR with x4 <= 0.02 (violations ~0.01, J
  // ~2.5): 1e3 takes 5-6 outer iterations where 1e2 takes 6-7 and 10 takes 7-9
  // (docs/performance.md, "Constraints"); lower it for constraints in large units.
  double initial_penalty = 1000.0;
  double penalty_factor = 10.0;   // rho *= this when the violation did not fall enough
  double max_penalty = 1e8;       // rho stops growing here
  int max_outer = 20;             // outer iterations at most; then infeasible (if violated)
  double violation_ratio = 0.25;  // "fell enough": to at most this times its previous value
};

struct SolverOptions {
  Method method = Method::kDdp;
  Backend backend = Backend::kStructured;
  int max_iterations = 100;  // 0: only roll out the initial controls (and compute their policy)
  // Wall-clock seconds a Solve may take, 0: no limit. Checked after every iteration (and every
  // constrained outer iteration): once reached the solve ends with status time_limit and the
  // last accepted iterate, a rollout of its controls like every iterate of single shooting.
  double time_limit = 0;
  // Converged when an accepted step, or the prediction for the full step, changes J by at
  // most cost_tolerance * |J|.
  double cost_tolerance = 1e-12;
  // Converged when max_i |d_i|_inf / (1 + |u_i|_inf) <= step_tolerance before a line search.
  double step_tolerance = 1e-9;
  // While control bounds bind, a cost change below cost_tolerance ends the solve only once the KKT
  // residual (summary.hpp) is at most this, or the predicted change is at rounding level: a
  // cost tolerance of 1e-12 leaves steps of ~1e-6 and residuals of ~1e-7 (paper CSTR, asymmetric
  // box). Unused without bounds.
  double kkt_tolerance = 1e-9;
  // converged also requires summary.stationarity (the exact projected gradient of J, relative
  // to 1 + |J|) to be at most this; where a convergence test holds above it the line search
  // still tries the step, and finding none ends the solve as stalled, not_stationary. A veto on
  // gross non-stationarity, not a precision target: where J is extremely curved (the CSTRs: ~1e11
  // along the gradient), rounding-level changes of the controls move it by ~1e-3
  // (cstr_nodelay: 2.1e-3 at iteration 13, 4e-9 after a step of 5e-14 in the controls; paper
  // CSTR 5.5e-5), while iLQR's non-stationary stop on the paper CSTR has 0.26 when its cost test
  // first holds, and the other shipped problems end below 1e-8 (docs/algorithm.md).
  double stationarity_tolerance = 1e-2;
  RegularizationOptions regularization;
  LineSearchOptions line_search;
  ConstraintOptions constraints;

  // One entry per broken rule (empty when valid); Validate() joins them into lines.
  struct Issue {
    std::string field;     // e.g. "line_search.alpha"
    std::string expected;  // e.g. "in (0, 1]"
    double found;
  };
  std::vector<Issue> Issues() const;
  std::string Validate() const;
};

// The config words of each enum (parsed by config/problem_config.cpp, printed by ToString).
inline constexpr EnumName<Method> kMethodNames[] = {{Method::kDdp, "ddp"}, {Method::kIlqr, "ilqr"}};
inline constexpr EnumName<Backend> kBackendNames[] = {{Backend::kStructured, "structured"},
                                                      {Backend::kDense, "dense"}};
inline constexpr EnumName<RegularizationType> kRegularizationTypeNames[] = {
    {RegularizationType::kState, "state"},
    {RegularizationType::kControl, "control"},
    {RegularizationType::kNone, "none"}};
inline constexpr EnumName<LineSearchType> kLineSearchTypeNames[] = {
    {LineSearchType::kBacktracking, "backtracking"}, {LineSearchType::kFixed, "fixed"}};

inline constexpr EnumName<GaussNewtonFallback> kGaussNewtonFallbackNames[] = {
    {GaussNewtonFallback::kAuto, "auto"},
    {GaussNewtonFallback::kAlways, "always"},
    {GaussNewtonFallback::kNever, "never"}};

inline const char* ToString(Method m) { return NameOf(kMethodNames, m); }
inline const char* ToString(Backend b) { return NameOf(kBackendNames, b); }
inline const char* ToString(RegularizationType t) { return NameOf(kRegularizationTypeNames, t); }
inline const char* ToString(LineSearchType t) { return NameOf(kLineSearchTypeNames, t); }
inline const char* ToString(GaussNewtonFallback f) { return NameOf(kGaussNewtonFallbackNames, f); }

}  // namespace ddpd
