// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Cholesky factor, solve and inverse of a small symmetric positive definite matrix (Q~_uu or a
// free block of it, m x m), with plain loops: for m of a few units Eigen's LLT and its
// triangular solves spend more on set-up than on arithmetic (measured with callgrind on the
// paper CSTR, m = 2). Every caller (the inverse control step at run-time and compile-time m, the
// box QP on its free block) uses these, so they all round the same way.
//
// The functions take their operands as anything indexable by (row, column): an Eigen matrix or
// map, or a callable (the box QP reads its free block through an index list). A compile-time m
// passed as a constant, with fixed-size operands, lets the compiler unroll the loops.

#include <Eigen/Core>
#include <cmath>

namespace ddpd {

// factor = L with a = L L^T, in factor's lower triangle (the strict upper one is not written),
// reading a(i, j) for i >= j only. Returns false, leaving factor unspecified, if a pivot is not
// positive or not finite (a not positive definite, or not finite).
template <typename Lower, typename Factor>
inline bool FactorSmallCholesky(Eigen::Index m, const Lower& a, Factor& factor) {
  for (Eigen::Index j = 0; j < m; ++j) {
    double pivot = a(j, j);
    for (Eigen::Index p = 0; p < j; ++p) pivot -= factor(j, p) * factor(j, p);
    if (!(pivot > 0) || !std::isfinite(pivot)) return false;
    const double diagonal = std::sqrt(pivot);
    factor(j, j) = diagonal;
    for (Eigen::Index i = j + 1; i < m; ++i) {
      double sum = a(i, j);
      for (Eigen::Index p = 0; p < j; ++p) sum -= factor(i, p) * factor(j, p);
      factor(i, j) = sum / diagonal;
    }
  }
  return true;
}

// Solves L L^T z = rhs in place (the first m entries), L from FactorSmallCholesky.
template <typename Factor, typename Rhs>
inline void SolveSmallCholesky(Eigen::Index m, const Factor& factor, Rhs& rhs) {
  for (Eigen::Index i = 0; i < m; ++i) {  // L y = rhs
    double sum = rhs(i);
    for (Eigen::Index p = 0; p < i; ++p) sum -= factor(i, p) * rhs(p);
    rhs(i) = sum / factor(i, i);
  }
  for (Eigen::Index i = m - 1; i >= 0; --i) {  // L^T z = y
    double sum = rhs(i);
    for (Eigen::Index p = i + 1; p < m; ++p) sum -= factor(p, i) * rhs(p);
    rhs(i) = sum / factor(i, i);
  }
}

// inverse = a^{-1} = L^{-T} L^{-1} (all of it, symmetric), L from FactorSmallCholesky.
template <typename Factor, typename Inverse>
inline void InvertSmallCholesky(Eigen::Index m, const Factor& factor, Inverse& inverse) {
  // L^{-1} into inverse's lower triangle (forward substitution, column by column) ...
  for (Eigen::Index c = 0; c < m; ++c) {
    inverse(c, c) = 1.0 / factor(c, c);
    for (Eigen::Index i = c + 1; i < m; ++i) {
      double sum = 0;
      for (Eigen::Index p = c; p < i; ++p) sum -= factor(i, p) * inverse(p, c);
      inverse(i, c) = sum / factor(i, i);
    }
  }
  // ... then L^{-T} L^{-1}, lower triangle first (it reads only entries of L^{-1} at or below
  // the row being written), mirrored to the upper one.
  for (Eigen::Index c = 0; c < m; ++c)
    for (Eigen::Index i = c; i < m; ++i) {
      double sum = 0;
      for (Eigen::Index p = i; p < m; ++p) sum += inverse(p, i) * inverse(p, c);
      inverse(i, c) = sum;
    }
  for (Eigen::Index c = 1; c < m; ++c)
    for (Eigen::Index i = 0; i < c; ++i) inverse(i, c) = inverse(c, i);
}

// Sets inverse = a^{-1} (reading a's lower triangle, m x m) and returns true if a is positive
// definite; returns false, leaving inverse unspecified, otherwise. factor is m x m workspace.
template <typename Lower, typename Factor, typename Inverse>
inline bool InvertSmallSpd(Eigen::Index m, const Lower& a, Factor& factor, Inverse& inverse) {
  if (!FactorSmallCholesky(m, a, factor)) return false;
  InvertSmallCholesky(m, factor, inverse);
  return true;
}

}  // namespace ddpd
