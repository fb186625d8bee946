// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Products with a short inner dimension (r = n, m or 2m, typically 1..8) for the structured
// backward pass, on raw column-major storage (its block loops are in the pass itself).
//
// Eigen's GEMM packs its operands, which costs more than the arithmetic when r is a few
// units, and its lazy product does not vectorise over rows for a runtime r. Long inner
// dimensions should use Eigen's GEMM instead (see UseSmallProduct).

#include <Eigen/Core>
#include <type_traits>

namespace ddpd {

struct ConstColumnMajorView {
  const double* data;
  Eigen::Index stride;  // distance between columns
};

struct ColumnMajorView {
  double* data;
  Eigen::Index stride;
  operator ConstColumnMajorView() const { return {data, stride}; }
};

// A right-hand operand: entry (p, c) at data[p * row_stride + c * col_stride], so that a
// transpose is a view, not a copy (only r coefficients are read per column of the product).
struct StridedView {
  const double* data;
  Eigen::Index row_stride;
  Eigen::Index col_stride;
  StridedView(const double* d, Eigen::Index rs, Eigen::Index cs)
      : data(d), row_stride(rs), col_stride(cs) {}
  StridedView(ConstColumnMajorView v) : StridedView(v.data, 1, v.stride) {}  // NOLINT: implicit
  StridedView(ColumnMajorView v) : StridedView(v.data, 1, v.stride) {}       // NOLINT: implicit
};

inline StridedView TransposeOf(ConstColumnMajorView v) { return {v.data, v.stride, 1}; }

template <typename Derived>
ColumnMajorView ViewOf(Eigen::DenseBase<Derived>& m) {
  return {m.derived().data(), m.derived().outerStride()};
}

template <typename Derived>
ConstColumnMajorView ViewOf(const Eigen::DenseBase<Derived>& m) {
  return {m.derived().data(), m.derived().outerStride()};
}

// A temporary block expression (e.g. m.middleCols(...)), writable if its matrix is.
template <typename Derived>
auto ViewOf(Eigen::DenseBase<Derived>&& m) {
  using Data = std::remove_pointer_t<decltype(m.derived().data())>;
  if constexpr (std::is_const_v<Data>)
    return ConstColumnMajorView{m.derived().data(), m.derived().outerStride()};
  else
    return ColumnMajorView{m.derived().data(), m.derived().outerStride()};
}

// dst(rows x cols) += left(rows x r) * right(r x cols); dst must not overlap left or right.
void AddSmallProduct(ColumnMajorView dst, ConstColumnMajorView left, StridedView right,
                     Eigen::Index rows, Eigen::Index cols, Eigen::Index r);

// dst(rows x cols) = left(rows x r) * right(r x cols).
void SetSmallProduct(ColumnMajorView dst, ConstColumnMajorView left, StridedView right,
                     Eigen::Index rows, Eigen::Index cols, Eigen::Index r);

// Where the small product is used instead of Eigen's GEMM. Measured with callgrind on the
// paper CSTR (r = 2..4: the small product wins by far); beyond a few units GEMM's packing pays.
inline bool UseSmallProduct(Eigen::Index r) { return r <= 8; }

namespace detail {

// W consecutive doubles as one GCC vector (lowered to the target's registers: two SSE2 or one
// AVX2 register for W = 4, one AVX-512 register for W = 8), loaded and stored unaligned.
// Passed by reference only: a vector argument or return value would depend on the target's ABI.
template <int W>
struct Lanes {
  typedef double type __attribute__((vector_size(8 * W)));
  __attribute__((always_inline)) static void Load(type& v, const double* p) {
    __builtin_memcpy(&v, p, sizeof v);
  }
  __attribute__((always_inline)) static void Store(double* p, const type& v) {
    __builtin_memcpy(p, &v, sizeof v);
  }
};

// Rows row..row+W-1 of the C columns of FixedColumnsProduct below.
template <int W, int C, int R>
__attribute__((always_inline)) inline void FixedColumnsRows(
    double* __restrict dst, Eigen::Index dst_stride, const double* __restrict left,
    Eigen::Index left_stride, const double (&coefficient)[C][R], Eigen::Index row) {
  using V = typename Lanes<W>::type;
  V in[R];
  for (int p = 0; p < R; ++p) Lanes<W>::Load(in[p], left + p * left_stride + row);
  for (int c = 0; c < C; ++c) {
    V sum;
    Lanes<W>::Load(sum, dst + c * dst_stride + row);
    for (int p = 0; p < R; ++p) sum += in[p] * coefficient[c][p];
    Lanes<W>::Store(dst + c * dst_stride + row, sum);
  }
}

}  // namespace detail

// dst(rows x C) += left(rows x R) * right(R x C), right(p, c) = right[p * right_row_stride + c *
// right_col_stride], for compile-time C and R (the structured pass's value update: one block
// column of C = n columns, R = m or 2m): the C x R coefficients are loaded once, and each
// vector of left is loaded once for all C columns, 8 rows at a time. Every entry adds its R
// terms to dst in the order p = 0..r-1, as AddSmallProduct does (the same bits where no
// multiply-add is fused; with -march=native the compiler may fuse either differently).
template <int C, int R>
__attribute__((always_inline)) inline void AddFixedColumnsProduct(
    double* __restrict dst, Eigen::Index dst_stride, const double* __restrict left,
    Eigen::Index left_stride, const double* __restrict right, Eigen::Index right_row_stride,
    Eigen::Index right_col_stride, Eigen::Index rows) {
  double coefficient[C][R];
  for (int c = 0; c < C; ++c)
    for (int p = 0; p < R; ++p)
      coefficient[c][p] = right[c * right_col_stride + p * right_row_stride];
  Eigen::Index row = 0;
  for (; row + 8 <= rows; row += 8)
    detail::FixedColumnsRows<8, C, R>(dst, dst_stride, left, left_stride, coefficient, row);
  if (row + 4 <= rows) {
    detail::FixedColumnsRows<4, C, R>(dst, dst_stride, left, left_stride, coefficient, row);
    row += 4;
  }
  for (; row < rows; ++row)
    detail::FixedColumnsRows<1, C, R>(dst, dst_stride, left, left_stride, coefficient, row);
}

// AddFixedColumnsProduct<C, R> compiled for baseline x86-64 and for AVX2 (chosen at run time,
// as the small product above), for C in {2, 3, 4} and R in {1, 2, 4}; null for other sizes.
// The structured pass looks it up once per problem.
using FixedColumnsProductFunction = void (*)(double*, Eigen::Index, const double*, Eigen::Index,
                                             const double*, Eigen::Index, Eigen::Index,
                                             Eigen::Index);
FixedColumnsProductFunction SelectFixedColumnsProduct(int columns, int r);

// Pointer to entry (row, col) of a view.
inline ColumnMajorView At(ColumnMajorView v, Eigen::Index row, Eigen::Index col) {
  return {v.data + row + col * v.stride, v.stride};
}
inline ConstColumnMajorView At(ConstColumnMajorView v, Eigen::Index row, Eigen::Index col) {
  return {v.data + row + col * v.stride, v.stride};
}

}  // namespace ddpd
