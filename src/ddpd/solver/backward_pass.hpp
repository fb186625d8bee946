// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Backward pass interface shared by the structured delayed recursion and the dense
// augmented-state reference. Both produce d_i, K_j(i) and the expected reduction
//   Delta J(alpha) = alpha * sum_i d_i^T Q_u + alpha^2 * sum_i 1/2 d_i^T Q_uu d_i
// with the regularised Q~ used for the gains and the unregularised Q_uu in the value update
// (Tassa, Erez & Todorov 2012, eq. 11; see docs/algorithm.md).

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "ddpd/solver/control_step.hpp"
#include "ddpd/solver/options.hpp"
#include "ddpd/solver/trajectory.hpp"

namespace ddpd {

struct ExpectedReduction {
  double linear = 0;     // sum d^T Q_u  (negative for a descent step)
  double quadratic = 0;  // sum 1/2 d^T Q_uu d
  // Predicted J_old - J_new for step length alpha.
  double At(double alpha) const { return -(alpha * linear + alpha * alpha * quadratic); }
};

struct BackwardPassSettings {
  Method method = Method::kDdp;
  RegularizationType regularization = RegularizationType::kState;
  double mu = 0;
  // When set, the pass writes the largest condition number max|eig| / min|eig| of the Q~_uu it
  // factors over its steps (infinity for a singular one); the solver asks for it only in the
  // pass of the written policy.
  double* q_uu_condition = nullptr;
};

// max|eig| / min|eig| of the symmetric a (eigen: sized for a, so that nothing allocates).
// One and two controls in closed form.
inline double ConditionNumber(const Matrix& a, Eigen::SelfAdjointEigenSolver<Matrix>& eigen) {
  constexpr double kInfinity = std::numeric_limits<double>::infinity();
  if (a.rows() == 1) return a(0, 0) != 0 ? 1.0 : kInfinity;
  if (a.rows() == 2) {
    const double mean = 0.5 * (a(0, 0) + a(1, 1)), half = 0.5 * (a(0, 0) - a(1, 1));
    const double radius = std::sqrt(half * half + a(1, 0) * a(1, 0));
    const double large = std::abs(mean) + radius, small = std::abs(std::abs(mean) - radius);
    return small > 0 ? large / small : kInfinity;
  }
  eigen.compute(a, Eigen::EigenvaluesOnly);
  if (eigen.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
  const auto magnitudes = eigen.eigenvalues().cwiseAbs();
  const double smallest = magnitudes.minCoeff(), largest = magnitudes.maxCoeff();
  return smallest > 0 ? largest / smallest : std::numeric_limits<double>::infinity();
}

class BackwardPass {
 public:
  virtual ~BackwardPass() = default;
  // jacobians[i]: the model Jacobian at (w_i, u_i) of nominal (see delayed_dynamics.hpp).
  // Computes the policy (d_i, K_j(i)) and the expected reduction along nominal.
  // Returns false when the control step is undefined at some step (a regularised Q_uu not
  // positive definite); the policy then is partly written and must not be used.
  virtual bool ComputePolicy(const Trajectory& nominal, const std::vector<Matrix>& jacobians,
                             const BackwardPassSettings& settings, Policy& policy,
                             ExpectedReduction& expected) = 0;
  // Forgets any state carried from pass to pass (the control step's warm start); the solver
  // calls it at the start of every solve.
  virtual void Reset() = 0;
};

// Each pass computes d and K through a ControlStep (control_step.hpp); null means its default
// unconstrained step (structured: MakeInverseControlStep; dense: MakeLltControlStep).
std::unique_ptr<BackwardPass> MakeStructuredBackwardPass(
    const Problem& problem, std::unique_ptr<ControlStep> control_step = nullptr);
std::unique_ptr<BackwardPass> MakeDenseBackwardPass(
    const Problem& problem, std::unique_ptr<ControlStep> control_step = nullptr);

}  // namespace ddpd
