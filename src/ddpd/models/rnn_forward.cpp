// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/models/rnn_forward.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace ddpd {
namespace {

// tanh(x) = -expm1(-2|x|) / (2 + expm1(-2|x|)) with the sign of x, and expm1(y) for y in
// [-40, 0] computed here without a library call or a branch, so that the loop over a matrix
// vectorises (a plain function of one double: the vector body and the scalar remainder do
// the same operations, entry by entry):
//   y = n ln2 + r, n = round(y / ln2), |r| <= ln2/2 (+ rounding); ln2 in two parts (fdlibm's
//   ln2_hi has 21 trailing zero bits, so n ln2_hi is exact for |n| <= 58)
//   expm1(r) = r (1 + r/2! + ... + r^12/13!)  (Taylor: the remainder r^14/14! e^|r| < 6e-18)
//   expm1(y) = (2^n - 1) + 2^n expm1(r)        (2^n - 1 exact for n >= -53)
// For n = 0 (|x| < ln2/4) the quotient has no cancellation, so the error is relative there
// too. |x| is capped at 20, where tanh is 1 - 8.5e-18, which rounds to 1. NaN stays NaN.
// The error bound (kFastTanhMaxError in rnn_forward.hpp) is checked over a dense grid by
// tests/test_rnn_models.cpp.
inline double FastTanh(double x) {
  constexpr double kLn2Hi = 6.93147180369123816490e-01;  // fdlibm
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  constexpr double kInvLn2 = 1.44269504088896338700e+00;
  constexpr double kShifter = 0x1.8p52;  // adding it rounds to an integer kept in the low bits
  const double magnitude = std::fabs(x);
  const double a = std::min(magnitude, 20.0);  // (20 < |x|) ? 20 : |x|, so NaN stays NaN
  const double y = -2.0 * a;
  const double shifted = y * kInvLn2 + kShifter;
  const double n = shifted - kShifter;
  const double r = (y - n * kLn2Hi) - n * kLn2Lo;
  double p = 1.0 / 6227020800.0;  // 1/13!
  p = p * r + 1.0 / 479001600.0;
  p = p * r + 1.0 / 39916800.0;
  p = p * r + 1.0 / 3628800.0;
  p = p * r + 1.0 / 362880.0;
  p = p * r + 1.0 / 40320.0;
  p = p * r + 1.0 / 5040.0;
  p = p * r + 1.0 / 720.0;
  p = p * r + 1.0 / 120.0;
  p = p * r + 1.0 / 24.0;
  p = p * r + 1.0 / 6.0;
  p = p * r + 0.5;
  p = p * r + 1.0;
  const double expm1_r = p * r;
  // 2^n from n's two's-complement bits in the low bits of shifted (n in [-58, 0]).
  uint64_t bits;
  std::memcpy(&bits, &shifted, sizeof bits);
  uint64_t shifter_bits;
  std::memcpy(&shifter_bits, &kShifter, sizeof shifter_bits);
  const uint64_t scale_bits = (bits - shifter_bits + 1023u) << 52;
  double scale;
  std::memcpy(&scale, &scale_bits, sizeof scale);
  const double expm1_y = (scale - 1.0) + scale * expm1_r;
  const double t = -expm1_y / (2.0 + expm1_y);
  return std::copysign(t, x);
}

}  // namespace

double RnnFastTanh(double x) { return FastTanh(x); }

void RnnTanhInPlace(RnnTanh tanh, Eigen::Ref<Matrix> values) {
  if (tanh == RnnTanh::kStd) {
    values.array() = values.array().tanh();
    return;
  }
  const Eigen::Index rows = values.rows();
  for (Eigen::Index c = 0; c < values.cols(); ++c) {
    double* __restrict column = values.col(c).data();
    for (Eigen::Index r = 0; r < rows; ++r) column[r] = FastTanh(column[r]);
  }
}

}  // namespace ddpd
