// SPDX-License-Identifier: BSD-3-Clause
// The short-inner-size product kernels of the structured backward pass (solver/small_product.hpp)
// against a plain triple loop: AddSmallProduct / SetSmallProduct for every inner size they
// special-case and a run-time one, and AddFixedColumnsProduct (the value update's fixed-size
// block-column kernel) for the column counts and inner sizes the pass instantiates, over row
// counts that exercise its 8-, 4- and 1-row paths; entries outside the written block must stay
// untouched.

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "ddpd/solver/small_product.hpp"

namespace ddpd {
namespace test {
namespace {

using Index = Eigen::Index;

// Operands in padded column-major storage (leading dimensions larger than the block), filled
// with seeded values in [-1, 1]; dst's padding holds a sentinel that must survive.
struct Operands {
  Index rows, cols, r, dst_stride, left_stride;
  std::vector<double> dst, left, right;  // right is r x cols, column-major, leading dimension r + 1
  Operands(Index rows_, Index cols_, Index r_, unsigned seed)
      : rows(rows_), cols(cols_), r(r_), dst_stride(rows_ + 3), left_stride(rows_ + 5) {
    std::mt19937 gen(seed);
    std::uniform_real_distribution<double> uniform(-1.0, 1.0);
    dst.assign(dst_stride * (cols + 1), 1e300);  // sentinel in the padding and an extra column
    for (Index c = 0; c < cols; ++c)
      for (Index i = 0; i < rows; ++i) dst[i + c * dst_stride] = uniform(gen);
    left.resize(left_stride * r);
    for (double& v : left) v = uniform(gen);
    right.resize((r + 1) * cols);
    for (double& v : right) v = uniform(gen);
  }
  double Right(Index p, Index c) const { return right[p + c * (r + 1)]; }
};

// Plain reference: expected = dst (or 0) + sum_p left(:, p) right(p, :), with the bound of each
// entry's rounding error: one rounding per term for either summation, so both stay within
// (r + 1) eps sum |terms| of the exact value (a multiply-add fused or not changes the roundings,
// not their number); twice that between the two.
void CheckAgainstPlain(const Operands& before, const std::vector<double>& after, bool accumulate) {
  const double eps = std::numeric_limits<double>::epsilon();
  for (Index c = 0; c < before.cols + 1; ++c)
    for (Index i = 0; i < before.dst_stride; ++i) {
      const double got = after[i + c * before.dst_stride];
      const double original = before.dst[i + c * before.dst_stride];
      if (c == before.cols || i >= before.rows) {
        REQUIRE(got == original);  // padding untouched (exactly: never written)
        continue;
      }
      double expected = accumulate ? original : 0.0;
      double magnitude = std::abs(expected);
      for (Index p = 0; p < before.r; ++p) {
        const double term = before.left[i + p * before.left_stride] * before.Right(p, c);
        expected += term;
        magnitude += std::abs(term);
      }
      REQUIRE(std::abs(got - expected) <= 2 * (before.r + 1) * eps * magnitude);
    }
}

}  // namespace

TEST_CASE("AddSmallProduct and SetSmallProduct agree with a plain triple loop", "[small_product]") {
  unsigned seed = 1;
  for (Index r : {1, 2, 3, 4, 5, 6, 8})  // 5: the run-time inner size
    for (Index rows : {0, 1, 3, 4, 7, 8, 9, 44})
      for (Index cols : {1, 2, 4, 10})
        for (bool accumulate : {true, false}) {
          const Operands before(rows, cols, r, seed++);
          std::vector<double> dst = before.dst;
          const ColumnMajorView d{dst.data(), before.dst_stride};
          const ConstColumnMajorView l{before.left.data(), before.left_stride};
          const StridedView right(before.right.data(), 1, before.r + 1);
          if (accumulate)
            AddSmallProduct(d, l, right, rows, cols, r);
          else
            SetSmallProduct(d, l, right, rows, cols, r);
          CheckAgainstPlain(before, dst, accumulate);
        }
}

template <int C, int R>
void CheckFixedColumns(unsigned& seed) {
  for (Index rows : {0, 1, 2, 3, 4, 5, 8, 12, 16, 20, 40, 44}) {
    const Operands before(rows, C, R, seed++);
    std::vector<double> dst = before.dst;
    AddFixedColumnsProduct<C, R>(dst.data(), before.dst_stride, before.left.data(),
                                 before.left_stride, before.right.data(), 1, R + 1, rows);
    CheckAgainstPlain(before, dst, true);
  }
}

TEST_CASE("AddFixedColumnsProduct agrees with a plain triple loop", "[small_product]") {
  unsigned seed = 1000;
  // The pass's (n, m or 2m): CSTR (4, 2 and 4), cart-pole (4, 1 and 2), SIR (3, 1 and 2),
  // pendulum and linear (2, 1 and 2), heated tanks (2, 2 and 4).
  CheckFixedColumns<4, 2>(seed);
  CheckFixedColumns<4, 4>(seed);
  CheckFixedColumns<4, 1>(seed);
  CheckFixedColumns<3, 1>(seed);
  CheckFixedColumns<3, 2>(seed);
  CheckFixedColumns<2, 1>(seed);
  CheckFixedColumns<2, 2>(seed);
  CheckFixedColumns<2, 4>(seed);
}

TEST_CASE("AddFixedColumnsProduct reads a transposed right operand through its strides",
          "[small_product]") {
  // The value update reads right(p, c) = panel(c0 + c, p): row stride = the panel's leading
  // dimension, column stride 1. Same numbers as a plain loop over that layout.
  const Index rows = 12, ld = 16;
  std::vector<double> dst(ld * 4, 0.5), left(ld * 4), panel(ld * 4);
  for (Index e = 0; e < ld * 4; ++e) {
    left[e] = std::sin(0.37 * static_cast<double>(e));
    panel[e] = std::cos(0.21 * static_cast<double>(e));
  }
  std::vector<double> expected = dst;
  for (Index c = 0; c < 4; ++c)
    for (Index i = 0; i < rows; ++i)
      for (Index p = 0; p < 4; ++p)
        expected[i + c * ld] += left[i + p * ld] * panel[2 + c + p * ld];
  AddFixedColumnsProduct<4, 4>(dst.data(), ld, left.data(), ld, panel.data() + 2, ld, 1, rows);
  for (Index e = 0; e < ld * 4; ++e)
    REQUIRE(std::abs(dst[e] - expected[e]) <= 10 * std::numeric_limits<double>::epsilon() * 4.5);
  // 10 eps * 4.5: five terms of magnitude <= 1 (0.5 + four products), two roundings each way.
}

}  // namespace test
}  // namespace ddpd
