// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Shared test builders: deterministic random matrices, a central-difference derivative checker,
// window buffers for model tests, the paper's CSTR problem and random linear-quadratic delayed
// problems. Everything random is drawn from a std::mt19937 with a seed chosen by the caller
// (never Eigen's Random, which uses rand()).

#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <memory>
#include <random>
#include <vector>

#include "ddpd/models/cstr.hpp"
#include "ddpd/models/euler_discretization.hpp"
#include "ddpd/models/linear_delayed.hpp"
#include "ddpd/models/quadratic_window_cost.hpp"
#include "ddpd/models/rnn_weights.hpp"
#include "ddpd/plants/observation.hpp"
#include "ddpd/solver/backward_pass.hpp"
#include "ddpd/solver/rollout.hpp"

namespace ddpd {
namespace test {

// The instrumented build (clang, ASan + UBSan, scripts/build_instrumented.sh) runs the suite
// 100-400x slower on Eigen-heavy code; tests that repeat a dense reference shorten it there.
#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kUnderSanitizers = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
inline constexpr bool kUnderSanitizers = true;
#else
inline constexpr bool kUnderSanitizers = false;
#endif
#else
inline constexpr bool kUnderSanitizers = false;
#endif

// ---------------------------------------------------------------------------------------------
// Random numbers

inline Matrix RandomMatrix(std::mt19937& rng, Eigen::Index rows, Eigen::Index cols,
                           double lo = -1.0, double hi = 1.0) {
  std::uniform_real_distribution<double> dist(lo, hi);
  Matrix a(rows, cols);
  for (Eigen::Index c = 0; c < cols; ++c)
    for (Eigen::Index r = 0; r < rows; ++r) a(r, c) = dist(rng);
  return a;
}

inline Vector RandomVector(std::mt19937& rng, Eigen::Index size, double lo = -1.0,
                           double hi = 1.0) {
  return RandomMatrix(rng, size, 1, lo, hi);
}

// Random delayed-RNN weights: lag weights uniform in +-lag_scale, biases in +-0.3, input
// weights in +-1 (drawn in that order, lag by lag).
inline RnnWeights RandomRnn(std::mt19937& rng, int n, int visible, int k, int m,
                            double lag_scale = 0.6) {
  RnnWeights w;
  w.delay_steps = k;
  w.state_dim = n;
  w.visible_dim = visible;
  w.control_dim = m;
  for (int j = 0; j <= k; ++j) {
    w.lag_weights.push_back(RandomMatrix(rng, n, n, -lag_scale, lag_scale));
    w.lag_biases.push_back(RandomVector(rng, n, -0.3, 0.3));
  }
  w.input_weight = RandomMatrix(rng, n, m, -1.0, 1.0);
  w.input_bias = RandomVector(rng, n, -0.3, 0.3);
  return w;
}

// Full (non-diagonal) symmetric positive definite matrix with eigenvalues >= min_eigenvalue.
inline Matrix RandomSpd(std::mt19937& rng, Eigen::Index n, double min_eigenvalue) {
  const Matrix a = RandomMatrix(rng, n, n);
  Matrix spd = a.transpose() * a;
  spd.diagonal().array() += min_eigenvalue;
  return 0.5 * (spd + spd.transpose());
}

// ---------------------------------------------------------------------------------------------
// Central-difference derivative checker.
//
// For a smooth f: R^p -> R^q the central difference (f(z + h e_c) - f(z - h e_c)) / (2h) has
// truncation error h^2/6 |f'''| and rounding error ~ eps |f| / h; the sum is smallest near
// h ~ (3 eps |f| / |f'''|)^(1/3), i.e. h ~ 1e-5 .. 1e-6 for unit-scale functions. Each caller
// picks h (and the tolerance) for its function and says why.

using VectorFunction = std::function<Vector(const Vector&)>;

struct DerivativeError {
  double max_abs = 0;  // max_{r,c} |analytic - numeric|
  double max_rel = 0;  // max_abs / max_{r,c} max(|analytic|, |numeric|)  (0 if both vanish)
  double scale = 0;    // the denominator of max_rel
  Eigen::Index row = -1, col = -1;  // where max_abs occurs
  Matrix numeric;
};

// q x p central-difference Jacobian of f at z with step h.
inline Matrix CentralDifferenceJacobian(const VectorFunction& f, const Vector& z, double h) {
  const Vector f0 = f(z);
  Matrix jac(f0.size(), z.size());
  Vector zp = z, zm = z;
  for (Eigen::Index c = 0; c < z.size(); ++c) {
    zp[c] = z[c] + h;
    zm[c] = z[c] - h;
    jac.col(c) = (f(zp) - f(zm)) / (zp[c] - zm[c]);  // the step actually taken, not 2h
    zp[c] = zm[c] = z[c];
  }
  return jac;
}

// Compares an analytic Jacobian of f at z (q x p) with central differences of step h.
inline DerivativeError CheckJacobian(const VectorFunction& f, const Vector& z,
                                     const Matrix& analytic, double h) {
  DerivativeError e;
  e.numeric = CentralDifferenceJacobian(f, z, h);
  if (e.numeric.rows() != analytic.rows() || e.numeric.cols() != analytic.cols()) {
    e.max_abs = e.max_rel = INFINITY;  // shape mismatch is a failure, never a pass
    return e;
  }
  for (Eigen::Index c = 0; c < analytic.cols(); ++c)
    for (Eigen::Index r = 0; r < analytic.rows(); ++r) {
      const double diff = std::abs(analytic(r, c) - e.numeric(r, c));
      if (!(diff <= e.max_abs)) {  // also catches NaN
        e.max_abs = diff;
        e.row = r;
        e.col = c;
      }
      e.scale = std::max({e.scale, std::abs(analytic(r, c)), std::abs(e.numeric(r, c))});
    }
  e.max_rel = e.scale > 0 ? e.max_abs / e.scale : e.max_abs;
  return e;
}

// Gradient of a scalar function as a 1 x p Jacobian.
inline DerivativeError CheckGradient(const std::function<double(const Vector&)>& f, const Vector& z,
                                     const Vector& analytic, double h) {
  return CheckJacobian([&](const Vector& y) { return Vector::Constant(1, f(y)); }, z,
                       analytic.transpose(), h);
}

// ---------------------------------------------------------------------------------------------
// Window storage for model tests: n x (k+1) columns, oldest first, exactly as a Trajectory
// stores them, so block(j) = x_{i-j} is column k - j.

struct WindowBuffer {
  WindowBuffer(int n, int k) : storage(Matrix::Zero(n, k + 1)), k_(k) {}
  Matrix storage;
  int k_;
  auto block(int j) { return storage.col(k_ - j); }
  auto block(int j) const { return storage.col(k_ - j); }
  WindowView view(double time = 0.0) const {
    return WindowView(storage.data() + k_ * storage.rows(), static_cast<int>(storage.rows()), k_,
                      time);
  }
};

// Bitwise equality (memcmp: -0.0 vs 0.0 or two NaN payloads count as different), for results
// that must be the same bits, not merely close.
inline bool SameBits(const Matrix& a, const Matrix& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
}
inline bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// ---------------------------------------------------------------------------------------------
// Problems

// The paper's CSTR (Section IV): Euler, P = I, R = 0.1 I, terminal weight I (same window as
// the stage cost, no target), constant history x0 = [0.15, -0.03, 0.1, 0].
inline Problem MakeCstrProblem(int delay_steps, int horizon = 100, double dt = 0.05,
                               CostWindow window = CostWindow::kHistory) {
  Problem p;
  p.dynamics =
      std::make_shared<EulerDiscretization>(std::make_shared<TwoStageCstr>(), dt, delay_steps);
  p.stage_cost = std::make_shared<QuadraticWindowCost>(
      Matrix::Identity(4, 4), 0.1 * Matrix::Identity(2, 2), Vector::Zero(4), window, delay_steps);
  p.terminal_cost = std::make_shared<QuadraticWindowCost>(Matrix::Identity(4, 4), Matrix(0, 0),
                                                          Vector::Zero(4), window, delay_steps);
  p.horizon = horizon;
  p.time_step = dt;
  Vector x0(4);
  x0 << 0.15, -0.03, 0.1, 0.0;
  p.initial_history = x0.replicate(1, delay_steps + 1);
  return p;
}

// A random linear-quadratic delayed problem together with its raw data, so that tests can
// solve it independently of the library.
struct LinearQuadraticData {
  int n = 0, m = 0, k = 0, horizon = 0;
  CostWindow window = CostWindow::kHistory;
  std::vector<Matrix> lags;                              // A_0..A_k
  Matrix input;                                          // B
  Vector offset;                                         // c
  Matrix state_weight, control_weight, terminal_weight;  // P, R, P_N
  Vector target;                                         // x*
  Matrix history;                                        // n x (k+1), column j = x_{-j}
  Problem problem;
};

// x_{i+1} = sum_j A_j x_{i-j} + B u_i + c. zero_lags lists lags j whose A_j is exactly zero.
// The A_j are scaled so that sum_j ||A_j||_inf <= 0.95: the plant is stable, and H of the
// condensed problem stays well conditioned over short horizons.
inline LinearQuadraticData MakeLinearQuadratic(std::mt19937& rng, int n, int m, int k, int horizon,
                                               CostWindow window,
                                               const std::vector<int>& zero_lags = {}) {
  LinearQuadraticData d;
  d.n = n;
  d.m = m;
  d.k = k;
  d.horizon = horizon;
  d.window = window;
  for (int j = 0; j <= k; ++j) {
    Matrix a = RandomMatrix(rng, n, n);
    if (std::find(zero_lags.begin(), zero_lags.end(), j) != zero_lags.end()) a.setZero();
    d.lags.push_back(a);
  }
  double total = 0;
  for (const Matrix& a : d.lags) total += a.cwiseAbs().rowwise().sum().maxCoeff();
  if (total > 0)
    for (Matrix& a : d.lags) a *= 0.95 / total;
  d.input = RandomMatrix(rng, n, m);
  d.offset = RandomVector(rng, n, -0.5, 0.5);
  d.state_weight = RandomSpd(rng, n, 0.5);
  d.control_weight = RandomSpd(rng, m, 0.2);
  d.terminal_weight = RandomSpd(rng, n, 1.0);
  d.target = RandomVector(rng, n);
  d.history = RandomMatrix(rng, n, k + 1);  // non-constant history

  d.problem.dynamics = std::make_shared<LinearDelayedDynamics>(d.lags, d.input, d.offset);
  d.problem.stage_cost =
      std::make_shared<QuadraticWindowCost>(d.state_weight, d.control_weight, d.target, window, k);
  d.problem.terminal_cost =
      std::make_shared<QuadraticWindowCost>(d.terminal_weight, Matrix(0, 0), d.target, window, k);
  d.problem.horizon = horizon;
  d.problem.time_step = 0.1;
  d.problem.initial_history = d.history;
  return d;
}

// x at times -k..N (column t + k) of x_{i+1} = sum_j A_j x_{i-j} + B u_i + c from d's history:
// the plant simulated on its own, for references that do not trust the model classes.
inline Matrix SimulateLinear(const LinearQuadraticData& d, const Matrix& controls) {
  Matrix x = Matrix::Zero(d.n, d.horizon + 1 + d.k);
  for (int j = 0; j <= d.k; ++j) x.col(d.k - j) = d.history.col(j);
  for (int i = 0; i < d.horizon; ++i) {
    Vector next = d.input * controls.col(i) + d.offset;
    for (int j = 0; j <= d.k; ++j) next += d.lags[j] * x.col(i - j + d.k);
    x.col(i + 1 + d.k) = next;
  }
  return x;
}

// ---------------------------------------------------------------------------------------------
// Driving the passes directly

// Model Jacobians at every step of traj (what the solver feeds its backward pass).
inline std::vector<Matrix> JacobiansAlong(const Problem& problem, const Trajectory& traj) {
  auto scratch = problem.dynamics->CreateScratch();
  std::vector<Matrix> jacobians(problem.horizon,
                                Matrix(problem.state_dim(), problem.dynamics->stacked_dim()));
  for (int i = 0; i < problem.horizon; ++i)
    problem.dynamics->Jacobian(traj.window(i), traj.controls.col(i), jacobians[i], scratch.get());
  return jacobians;
}

// Open-loop rollout of the given controls (m x N); returns the trajectory with its cost.
inline Trajectory RolloutControls(const Problem& problem, const Matrix& controls,
                                  bool* finite = nullptr) {
  Trajectory traj(problem);
  traj.controls = controls;
  RolloutWorkspace ws(problem);
  const bool ok = RolloutOpenLoop(problem, traj, ws);
  if (finite) *finite = ok;
  return traj;
}

// Normwise relative difference max|a - b| / max|b| (b = 0: the absolute difference).
inline double RelativeDifference(const Matrix& a, const Matrix& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols() || !a.allFinite()) return INFINITY;
  const double diff = (a - b).cwiseAbs().maxCoeff(), scale = b.cwiseAbs().maxCoeff();
  return scale > 0 ? diff / scale : diff;
}

inline double RelativeDifference(double a, double b) {
  if (!std::isfinite(a)) return INFINITY;
  return b != 0 ? std::abs(a - b) / std::abs(b) : std::abs(a - b);
}

// ---------------------------------------------------------------------------------------------
// Observations

// The plant as the first `dim` states of a network: what the observer measures of it.
class HeadObservation final : public Observation {
 public:
  HeadObservation(int n, int dim) : n_(n), dim_(dim) {}
  std::string name() const override { return "head"; }
  int plant_state_dim() const override { return n_; }
  int dim() const override { return dim_; }
  void Map(ConstVectorRef x, VectorRef y, ObservationScratch*) const override { y = x.head(dim_); }
  void Jacobian(ConstVectorRef, MatrixRef j, ObservationScratch*) const override {
    j.setIdentity();
  }
  Vector RestValue() const override { return Vector::Zero(dim_); }

 private:
  int n_, dim_;
};

}  // namespace test
}  // namespace ddpd
