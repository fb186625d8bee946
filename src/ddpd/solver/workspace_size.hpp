// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// What a Solver allocates when it is constructed, from the problem's sizes alone
// (SolverWorkspace): what a caller checks against a memory budget before building anything
// large. Each part of the solver states its own share in its own .cpp file, next to the
// constructor whose buffers it counts, so that a change to one shows in the other.
//
// Not counted: what the model allocates for itself (ModelDynamics::CreateScratch, one per
// backward pass, rollout workspace and the solver's Jacobians) and the parts' fixed-size
// objects.

#include <cstdint>

namespace ddpd {

struct Problem;
struct SolverOptions;

// The sizes the solver's buffers depend on.
struct SolverDimensions {
  double n = 0;              // state
  double m = 0;              // control
  double k = 0;              // delays: k+1 lags in a window
  double horizon = 0;        // N
  double active_blocks = 0;  // lags the dynamics depend on, |A|
  bool bounded = false;      // control bounds active: the box step's buffers

  static SolverDimensions Of(const Problem& problem);
  double window() const { return (k + 1) * n; }             // s = (k+1)n
  double stacked() const { return active_blocks * n + m; }  // S = |A|n + m: a Jacobian's columns
};

struct WorkspaceSize {
  double doubles = 0;      // entries of the Eigen buffers
  double other_bytes = 0;  // of the other buffers (flags, indices, arrays of matrices)
  double buffers = 0;      // separately allocated buffers, each with an allocator's overhead

  // Bytes, with per_buffer bytes of overhead for each buffer (allocator header, alignment).
  double Bytes(double per_buffer) const { return 8 * doubles + other_bytes + per_buffer * buffers; }
  WorkspaceSize& operator+=(const WorkspaceSize& other) {
    doubles += other.doubles;
    other_bytes += other.other_bytes;
    buffers += other.buffers;
    return *this;
  }
};

inline WorkspaceSize operator+(WorkspaceSize a, const WorkspaceSize& b) { return a += b; }
inline WorkspaceSize operator*(double copies, const WorkspaceSize& a) {
  return {copies * a.doubles, copies * a.other_bytes, copies * a.buffers};
}

// The whole solver (solver.cpp), and its parts.
WorkspaceSize SolverWorkspace(const SolverDimensions& d, const SolverOptions& options);
WorkspaceSize TrajectoryWorkspace(const SolverDimensions& d);              // trajectory.cpp
WorkspaceSize PolicyWorkspace(const SolverDimensions& d);                  // trajectory.cpp
WorkspaceSize RolloutWorkspaceSize(const SolverDimensions& d);             // rollout.cpp
WorkspaceSize StructuredBackwardPassWorkspace(const SolverDimensions& d);  // its .cpp
WorkspaceSize DenseBackwardPassWorkspace(const SolverDimensions& d);       // its .cpp
WorkspaceSize InverseControlStepWorkspace(const SolverDimensions& d);      // control_step.cpp
WorkspaceSize LltControlStepWorkspace(const SolverDimensions& d);          // control_step.cpp
WorkspaceSize BoxControlStepWorkspace(const SolverDimensions& d);          // box_control_step.cpp

// A pass's CostDerivatives, as CostDerivatives::Resize (model/problem.cpp) sizes them.
inline WorkspaceSize CostDerivativesWorkspace(const SolverDimensions& d) {
  const double blocks = d.k + 1;
  return {d.n * blocks + d.m + d.n * d.n * blocks + d.n * d.m + d.m * d.m, 0, 5};
}

}  // namespace ddpd
