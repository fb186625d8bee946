// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Notation (paper, eq:fdelay): the window w_i = (x_i, x_{i-1}, ..., x_{i-k}); block j is
// x^j := x_{i-j}. Trajectories are stored as one n x (N+1+k) column-major matrix whose
// column c holds the state at time c - k, so a window is k+1 consecutive columns and a
// WindowView is a pointer into that storage: no copy is ever made to form a window.

#include <Eigen/Core>

// The library and every program using its headers must agree on Eigen's alignment, whatever
// vector ISA each is compiled for (a mismatch frees memory the wrong way and crashes). The
// ddpd::core CMake target and ddpd.pc define both; docs/library.md says why.
#if !defined(EIGEN_MAX_ALIGN_BYTES) || EIGEN_MAX_ALIGN_BYTES != 64 || \
    !defined(EIGEN_MAX_STATIC_ALIGN_BYTES) || EIGEN_MAX_STATIC_ALIGN_BYTES != 64
#error \
    "ddpd: define EIGEN_MAX_ALIGN_BYTES=64 and EIGEN_MAX_STATIC_ALIGN_BYTES=64 before any Eigen header (link the ddpd::core target or use pkg-config's cflags)"
#endif

namespace ddpd {

using Vector = Eigen::VectorXd;
using Matrix = Eigen::MatrixXd;
using VectorRef = Eigen::Ref<Vector>;
using MatrixRef = Eigen::Ref<Matrix>;
using ConstVectorRef = const Eigen::Ref<const Vector>&;
using ConstMatrixRef = const Eigen::Ref<const Matrix>&;

// Non-owning view of x_i, x_{i-1}, ..., x_{i-k} stored oldest-first and contiguous, with the
// time t_i = i dt of its newest state (for time-varying models and costs; 0 when unknown).
class WindowView {
 public:
  WindowView(const double* newest, int state_dim, int num_delays, double time = 0.0)
      : newest_(newest), state_dim_(state_dim), num_delays_(num_delays), time_(time) {}

  int state_dim() const { return state_dim_; }
  int num_delays() const { return num_delays_; }
  int num_blocks() const { return num_delays_ + 1; }
  double time() const { return time_; }

  // Block j = x_{i-j}, j = 0..k.
  Eigen::Map<const Vector> block(int j) const {
    return Eigen::Map<const Vector>(newest_ - j * state_dim_, state_dim_);
  }

 private:
  const double* newest_;
  int state_dim_;
  int num_delays_;
  double time_;
};

}  // namespace ddpd
