#pragma once
// Inverse of a small symmetric positive definite matrix (Q~_uu, m x m) through its Cholesky
// factor, with plain loops: for m of a few units Eigen's LLT and its triangular solves spend
// more on set-up than on arithmetic (measured with callgrind on the paper CSTR, m = 2).

#include <cmath>

#include "ddpd/core/window.hpp"

namespace ddpd {

// Sets inverse = a^{-1} (reading a's lower triangle) and returns true if a is positive
// definite; returns false, leaving inverse unspecified, if a pivot is not positive or not
// finite. factor is m x m workspace.
inline bool InvertSymmetricPositiveDefinite(const Matrix& a, Matrix& factor, Matrix& inverse) {
  const Eigen::Index m = a.rows();
  // a = L L^T, L in factor's lower triangle.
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
  // L^{-1} into inverse's lower triangle (forward substitution, column by column) ...
  for (Eigen::Index c = 0; c < m; ++c) {
    inverse(c, c) = 1.0 / factor(c, c);
    for (Eigen::Index i = c + 1; i < m; ++i) {
      double sum = 0;
      for (Eigen::Index p = c; p < i; ++p) sum -= factor(i, p) * inverse(p, c);
      inverse(i, c) = sum / factor(i, i);
    }
  }
  // ... then a^{-1} = L^{-T} L^{-1}, lower triangle first (it reads only entries of L^{-1} at
  // or below the row being written), mirrored to the upper one.
  for (Eigen::Index c = 0; c < m; ++c)
    for (Eigen::Index i = c; i < m; ++i) {
      double sum = 0;
      for (Eigen::Index p = i; p < m; ++p) sum += inverse(p, i) * inverse(p, c);
      inverse(i, c) = sum;
    }
  for (Eigen::Index c = 1; c < m; ++c)
    for (Eigen::Index i = 0; i < c; ++i) inverse(i, c) = inverse(c, i);
  return true;
}

}  // namespace ddpd
