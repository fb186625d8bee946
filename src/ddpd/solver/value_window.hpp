// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The value expansion of the structured backward pass (structured_backward_pass.cpp) over the
// k+1 lags of a window: the gradient blocks V_j and the Hessian blocks V_jl, j, l = 0..k, each
// n (x n), named by their lags.
//
// They live in one (k+1)n square buffer and one (k+1)n vector whose lag j sits in physical slot
// (j + offset) mod (k+1). Going from step i+1 to step i, lag j of the new expansion starts from
// lag j+1 of the old one: Shift increments the offset, which relabels every block at once with
// no copy, and the slot that held lag 0 becomes the new oldest lag k, cleared (it has no term
// of the old expansion).
//
// Only the lower triangle in lags is kept: block (j, l), j >= l, at physical (slot j, slot l),
// diagonal blocks in full. Relabelling keeps the order of j and l, so the kept set is the same
// before and after a shift: lag l's column is physical column slot(l) from row slot(l) on,
// wrapping once at the end of the buffer. Lag 0's column is a whole physical column (so
// V_{:,0} is read in one piece), and the new lag k is a whole physical row (so clearing it is
// one row slab; the stale rest of its column is never read again). Nothing is mirrored.
//
// Other buffers with (k+1)n rows can follow the same relabelling: row(j) is where lag j starts
// in any of them, and ForSlots walks the slots of a range of lags in at most two contiguous
// pieces.
//
// N > 0: n fixed at compile time (the blocks are fixed-size maps, whose loops unroll); N = 0:
// any n.

#include <algorithm>

#include "ddpd/core/window.hpp"

namespace ddpd {

template <int N>
class ValueWindow {
 public:
  static constexpr int kN = N > 0 ? N : Eigen::Dynamic;
  using HessianBlock = Eigen::Map<Eigen::Matrix<double, kN, kN>, 0, Eigen::OuterStride<>>;
  using GradientBlock = Eigen::Map<Eigen::Matrix<double, kN, 1>>;
  // n rows of any number of columns, of a buffer laid out in slots.
  using Rows = Eigen::Map<Eigen::Matrix<double, kN, Eigen::Dynamic>, 0, Eigen::OuterStride<>>;

  ValueWindow(int n, int num_lags)
      : n_(n), lags_(num_lags), size_(n * num_lags), hessian_(size_, size_), gradient_(size_) {}

  int n() const { return N > 0 ? N : n_; }

  // Lag j's physical slot, (j + offset) mod (k+1), and its inverse (no integer division).
  int slot(int j) const {
    const int s = j + offset_;
    return s >= lags_ ? s - lags_ : s;
  }
  int logical(int physical) const {
    const int j = physical - offset_;
    return j < 0 ? j + lags_ : j;
  }
  // Where lag j's n rows start.
  Eigen::Index row(int j) const { return Eigen::Index{slot(j)} * n(); }

  // Calls fn(first_slot, count) for the physical slots of lags first..last: one contiguous
  // range, or two where the ring wraps.
  template <typename Fn>
  void ForSlots(int first, int last, Fn&& fn) const {
    const int begin = slot(first), count = last - first + 1;
    if (count <= 0) return;
    const int head = std::min(count, lags_ - begin);
    fn(begin, head);
    if (count > head) fn(0, count - head);
  }

  // Lag j = slot j, every Hessian block zero (the gradient is left to the caller to set).
  void Reset() {
    offset_ = 0;
    hessian_.setZero();
  }
  // Lag j becomes lag j + 1; the new lag k (the old lag 0's slot) is cleared: its kept row of
  // Hessian blocks and its gradient.
  void Shift() {
    offset_ = (offset_ + 1) % lags_;
    const int k = lags_ - 1;
    // As n rows of compile-time size where n is: Eigen's run-time-size blocks pay a loop set-up
    // per column, which for n = 4 cost more than the stores.
    Rows(hessian_.data() + row(k), n(), size_, Eigen::OuterStride<>(size_)).setZero();
    gradient(k).setZero();
  }

  // V_jl for j >= l (the kept triangle).
  HessianBlock hessian(int j, int l) {
    return HessianBlock(hessian_.data() + row(j) + row(l) * size_, n(), n(),
                        Eigen::OuterStride<>(size_));
  }
  // V_j.
  GradientBlock gradient(int j) { return GradientBlock(gradient_.data() + row(j), n()); }

  // The buffers themselves, for the kernels that walk them in slots.
  Matrix& hessian_slots() { return hessian_; }
  Vector& gradient_slots() { return gradient_; }

 private:
  int n_, lags_, size_;
  int offset_ = 0;
  Matrix hessian_;   // V_jl, physical slots, lower triangle in lags
  Vector gradient_;  // V_j, physical slots
};

}  // namespace ddpd
