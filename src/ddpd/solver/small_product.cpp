// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/solver/small_product.hpp"

// For a compile-time r every entry of dst is read and written once and the row loop
// vectorises; other r fall back to one axpy per inner index. The same loops are compiled a
// second time for AVX2 and chosen once at run time where the CPU has it: twice the doubles
// per instruction without requiring AVX2 of the build machine's users. Only mul and add are
// used (no FMA), and each entry sums its terms in the same order in both versions, so both
// give bit-identical results.

namespace ddpd {
namespace {

using Index = Eigen::Index;

template <int R, bool kAccumulate>
__attribute__((always_inline)) inline void FixedProduct(
    double* __restrict dst, Index dst_stride, const double* __restrict left, Index left_stride,
    const double* __restrict right, Index right_row_stride, Index right_col_stride, Index rows,
    Index cols) {
  for (Index c = 0; c < cols; ++c) {
    double* __restrict column = dst + c * dst_stride;
    double coefficient[R];
    for (int p = 0; p < R; ++p) coefficient[p] = right[c * right_col_stride + p * right_row_stride];
    for (Index row = 0; row < rows; ++row) {
      double sum = kAccumulate ? column[row] : 0.0;
      for (int p = 0; p < R; ++p) sum += left[p * left_stride + row] * coefficient[p];
      column[row] = sum;
    }
  }
}

template <bool kAccumulate>
__attribute__((always_inline)) inline void RuntimeProduct(
    double* __restrict dst, Index dst_stride, const double* __restrict left, Index left_stride,
    const double* __restrict right, Index right_row_stride, Index right_col_stride, Index rows,
    Index cols, Index r) {
  for (Index c = 0; c < cols; ++c) {
    double* __restrict column = dst + c * dst_stride;
    if (!kAccumulate)
      for (Index row = 0; row < rows; ++row) column[row] = 0;
    for (Index p = 0; p < r; ++p) {
      const double coefficient = right[c * right_col_stride + p * right_row_stride];
      const double* __restrict source = left + p * left_stride;
      for (Index row = 0; row < rows; ++row) column[row] += source[row] * coefficient;
    }
  }
}

template <bool kAccumulate>
__attribute__((always_inline)) inline void Product(ColumnMajorView dst, ConstColumnMajorView left,
                                                   StridedView right, Index rows, Index cols,
                                                   Index r) {
  const auto d = dst.data;
  const auto ds = dst.stride;
  const auto l = left.data;
  const auto ls = left.stride;
  const auto rt = right.data;
  const auto rs = right.row_stride;
  const auto rc = right.col_stride;
  switch (r) {
    case 1:
      return FixedProduct<1, kAccumulate>(d, ds, l, ls, rt, rs, rc, rows, cols);
    case 2:
      return FixedProduct<2, kAccumulate>(d, ds, l, ls, rt, rs, rc, rows, cols);
    case 3:
      return FixedProduct<3, kAccumulate>(d, ds, l, ls, rt, rs, rc, rows, cols);
    case 4:
      return FixedProduct<4, kAccumulate>(d, ds, l, ls, rt, rs, rc, rows, cols);
    case 6:
      return FixedProduct<6, kAccumulate>(d, ds, l, ls, rt, rs, rc, rows, cols);
    case 8:
      return FixedProduct<8, kAccumulate>(d, ds, l, ls, rt, rs, rc, rows, cols);
    default:
      return RuntimeProduct<kAccumulate>(d, ds, l, ls, rt, rs, rc, rows, cols, r);
  }
}

using ProductFunction = void (*)(ColumnMajorView, ConstColumnMajorView, StridedView, Index, Index,
                                 Index);

template <bool kAccumulate>
void BaselineProduct(ColumnMajorView dst, ConstColumnMajorView left, StridedView right, Index rows,
                     Index cols, Index r) {
  Product<kAccumulate>(dst, left, right, rows, cols, r);
}

#if defined(__x86_64__) && defined(__GNUC__)
template <bool kAccumulate>
__attribute__((target("avx2"))) void Avx2Product(ColumnMajorView dst, ConstColumnMajorView left,
                                                 StridedView right, Index rows, Index cols,
                                                 Index r) {
  Product<kAccumulate>(dst, left, right, rows, cols, r);
}

template <bool kAccumulate>
ProductFunction SelectProduct() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") ? &Avx2Product<kAccumulate> : &BaselineProduct<kAccumulate>;
}
#else
template <bool kAccumulate>
ProductFunction SelectProduct() {
  return &BaselineProduct<kAccumulate>;
}
#endif

template <int C, int R>
void BaselineFixedColumns(double* dst, Index dst_stride, const double* left, Index left_stride,
                          const double* right, Index right_row_stride, Index right_col_stride,
                          Index rows) {
  AddFixedColumnsProduct<C, R>(dst, dst_stride, left, left_stride, right, right_row_stride,
                               right_col_stride, rows);
}

#if defined(__x86_64__) && defined(__GNUC__)
template <int C, int R>
__attribute__((target("avx2"))) void Avx2FixedColumns(double* dst, Index dst_stride,
                                                      const double* left, Index left_stride,
                                                      const double* right, Index right_row_stride,
                                                      Index right_col_stride, Index rows) {
  AddFixedColumnsProduct<C, R>(dst, dst_stride, left, left_stride, right, right_row_stride,
                               right_col_stride, rows);
}

template <int C, int R>
FixedColumnsProductFunction FixedColumnsFor() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") ? &Avx2FixedColumns<C, R> : &BaselineFixedColumns<C, R>;
}
#else
template <int C, int R>
FixedColumnsProductFunction FixedColumnsFor() {
  return &BaselineFixedColumns<C, R>;
}
#endif

template <int C>
FixedColumnsProductFunction FixedColumnsForInner(int r) {
  switch (r) {
    case 1:
      return FixedColumnsFor<C, 1>();
    case 2:
      return FixedColumnsFor<C, 2>();
    case 4:
      return FixedColumnsFor<C, 4>();
    default:
      return nullptr;
  }
}

}  // namespace

FixedColumnsProductFunction SelectFixedColumnsProduct(int columns, int r) {
  switch (columns) {
    case 2:
      return FixedColumnsForInner<2>(r);
    case 3:
      return FixedColumnsForInner<3>(r);
    case 4:
      return FixedColumnsForInner<4>(r);
    default:
      return nullptr;
  }
}

void AddSmallProduct(ColumnMajorView dst, ConstColumnMajorView left, StridedView right, Index rows,
                     Index cols, Index r) {
  static const ProductFunction product = SelectProduct<true>();
  product(dst, left, right, rows, cols, r);
}

void SetSmallProduct(ColumnMajorView dst, ConstColumnMajorView left, StridedView right, Index rows,
                     Index cols, Index r) {
  static const ProductFunction product = SelectProduct<false>();
  product(dst, left, right, rows, cols, r);
}

}  // namespace ddpd
