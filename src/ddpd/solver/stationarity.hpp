// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The checks after a solve, along the returned trajectory, with no regularisation and no policy:
//
// - the exact gradient of J in the controls, by one adjoint pass through the window structure:
//   with p_t = dJ/dx_t (t = 1..N; the history cannot move),
//     p_t = sum_{i=t}^{min(t+k, N-1)} (L_j(i) + [j in A] f_j(i)^T p_{i+1}) + [N-t <= k] L_N,(N-t)
//   for j = i - t (x_t is block j of window i), and g_i = L_u(i) + f_u(i)^T p_{i+1}. Unlike the
//   backward pass's Q_u, which is the derivative along the policy's feedback (its V' carries
//   K^T Q_u), this is dJ/du_i with every other control held;
// - the stationarity measure max |P(g)| / (1 + |J|), P the projection onto the control box;
// - the explicit Euler step's growth against the exact flow's (SolveDiagnostics).
//
// Buffers are sized once by the constructor; nothing here allocates.

#include <Eigen/Eigenvalues>
#include <vector>

#include "ddpd/solver/summary.hpp"
#include "ddpd/solver/trajectory.hpp"

namespace ddpd {

struct SolverDimensions;
struct WorkspaceSize;

class FinalChecks {
 public:
  explicit FinalChecks(const Problem& problem);

  // The exact gradient (m x N) at traj, jacobians[i] the model Jacobian at its step i.
  const Matrix& Gradient(const Trajectory& traj, const std::vector<Matrix>& jacobians);
  // max_{i,c} |P(g)_{ic}| / (1 + |J|) of the last Gradient, at traj's controls and cost.
  double Stationarity(const Trajectory& traj) const;
  // Writes the unstable-step fields of diagnostics (zero for a model that is not explicit Euler).
  void CheckEulerSteps(const std::vector<Matrix>& jacobians, SolveDiagnostics& diagnostics);

 private:
  const Problem& problem_;
  CostScratches costs_;
  CostDerivatives cost_;
  Matrix adjoint_;   // n x (N + 1): column t is p_t
  Matrix gradient_;  // m x N
  Matrix step_;      // n x n: dt F_x = f_0 - I
  Eigen::EigenSolver<Matrix> eigen_;
};

// The constructor's buffers: the cost derivatives, adjoint_, gradient_, step_ and the eigen
// solver's (about 5 n x n matrices and vectors).
WorkspaceSize FinalChecksWorkspace(const SolverDimensions& d);

}  // namespace ddpd
