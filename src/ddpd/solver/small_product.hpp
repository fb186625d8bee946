#pragma once
// dst += left * right for the short inner dimensions of the structured backward pass
// (r = n, m or 2m, typically 1..8) on raw column-major storage.
//
// Eigen's GEMM packs its operands, which costs more than the arithmetic when r is a few
// units, and its lazy product does not vectorise over rows for a runtime r. Here, for a
// compile-time r, every entry of dst is read and written once and the row loop vectorises;
// other r fall back to one axpy per inner index. Long inner dimensions should use Eigen's
// GEMM instead (see UseSmallProduct).

#include <Eigen/Core>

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

template <typename Derived>
ColumnMajorView ViewOf(Eigen::DenseBase<Derived>& m) {
  return {m.derived().data(), m.derived().outerStride()};
}

template <typename Derived>
ConstColumnMajorView ViewOf(const Eigen::DenseBase<Derived>& m) {
  return {m.derived().data(), m.derived().outerStride()};
}

namespace detail {

template <int R, bool kAccumulate>
void SmallProductFixed(double* __restrict dst, Eigen::Index dst_stride,
                          const double* __restrict left, Eigen::Index left_stride,
                          const double* __restrict right, Eigen::Index right_stride,
                          Eigen::Index rows, Eigen::Index cols) {
  for (Eigen::Index c = 0; c < cols; ++c) {
    double* __restrict column = dst + c * dst_stride;
    const double* __restrict coefficient = right + c * right_stride;
    for (Eigen::Index row = 0; row < rows; ++row) {
      double sum = kAccumulate ? column[row] : 0.0;
      for (int p = 0; p < R; ++p) sum += left[p * left_stride + row] * coefficient[p];
      column[row] = sum;
    }
  }
}

template <bool kAccumulate>
void SmallProductRuntime(double* __restrict dst, Eigen::Index dst_stride,
                                   const double* __restrict left, Eigen::Index left_stride,
                                   const double* __restrict right, Eigen::Index right_stride,
                                   Eigen::Index rows, Eigen::Index cols, Eigen::Index r) {
  for (Eigen::Index c = 0; c < cols; ++c) {
    double* __restrict column = dst + c * dst_stride;
    if (!kAccumulate)
      for (Eigen::Index row = 0; row < rows; ++row) column[row] = 0;
    for (Eigen::Index p = 0; p < r; ++p) {
      const double coefficient = right[c * right_stride + p];
      const double* __restrict source = left + p * left_stride;
      for (Eigen::Index row = 0; row < rows; ++row) column[row] += source[row] * coefficient;
    }
  }
}

}  // namespace detail

// Inner dimensions up to this size are cheaper here than in Eigen's GEMM (measured with
// callgrind on the paper CSTR, r = 2..4, and the RNN pendulum, r = 32).
inline bool UseSmallProduct(Eigen::Index r) { return r <= 8; }

namespace detail {

template <bool kAccumulate>
void SmallProduct(ColumnMajorView dst, ConstColumnMajorView left, ConstColumnMajorView right,
                  Eigen::Index rows, Eigen::Index cols, Eigen::Index r) {
  const auto d = dst.data;
  const auto ds = dst.stride;
  const auto l = left.data;
  const auto ls = left.stride;
  const auto rt = right.data;
  const auto rs = right.stride;
  switch (r) {
    case 1: return SmallProductFixed<1, kAccumulate>(d, ds, l, ls, rt, rs, rows, cols);
    case 2: return SmallProductFixed<2, kAccumulate>(d, ds, l, ls, rt, rs, rows, cols);
    case 3: return SmallProductFixed<3, kAccumulate>(d, ds, l, ls, rt, rs, rows, cols);
    case 4: return SmallProductFixed<4, kAccumulate>(d, ds, l, ls, rt, rs, rows, cols);
    case 6: return SmallProductFixed<6, kAccumulate>(d, ds, l, ls, rt, rs, rows, cols);
    case 8: return SmallProductFixed<8, kAccumulate>(d, ds, l, ls, rt, rs, rows, cols);
    default: return SmallProductRuntime<kAccumulate>(d, ds, l, ls, rt, rs, rows, cols, r);
  }
}

}  // namespace detail

// dst(rows x cols) += left(rows x r) * right(r x cols); dst must not overlap left or right.
inline void AddSmallProduct(ColumnMajorView dst, ConstColumnMajorView left,
                            ConstColumnMajorView right, Eigen::Index rows, Eigen::Index cols,
                            Eigen::Index r) {
  detail::SmallProduct<true>(dst, left, right, rows, cols, r);
}

// dst(rows x cols) = left(rows x r) * right(r x cols).
inline void SetSmallProduct(ColumnMajorView dst, ConstColumnMajorView left,
                            ConstColumnMajorView right, Eigen::Index rows, Eigen::Index cols,
                            Eigen::Index r) {
  detail::SmallProduct<false>(dst, left, right, rows, cols, r);
}

// dst(rows x cols) += src(rows x cols), or += src^T with src cols x rows; and dst = 0. Eigen's
// block assignment re-derives alignment for every column, which dominates at 4-row blocks.
inline void AddBlock(ColumnMajorView dst, ConstColumnMajorView src, Eigen::Index rows,
                     Eigen::Index cols) {
  for (Eigen::Index c = 0; c < cols; ++c) {
    double* __restrict d = dst.data + c * dst.stride;
    const double* __restrict s = src.data + c * src.stride;
    for (Eigen::Index r = 0; r < rows; ++r) d[r] += s[r];
  }
}

inline void AddTransposedBlock(ColumnMajorView dst, ConstColumnMajorView src, Eigen::Index rows,
                               Eigen::Index cols) {
  for (Eigen::Index c = 0; c < cols; ++c) {
    double* __restrict d = dst.data + c * dst.stride;
    for (Eigen::Index r = 0; r < rows; ++r) d[r] += src.data[c + r * src.stride];
  }
}

inline void ZeroBlock(ColumnMajorView dst, Eigen::Index rows, Eigen::Index cols) {
  for (Eigen::Index c = 0; c < cols; ++c)
    for (Eigen::Index r = 0; r < rows; ++r) dst.data[r + c * dst.stride] = 0;
}

// Pointer to entry (row, col) of a view.
inline ColumnMajorView At(ColumnMajorView v, Eigen::Index row, Eigen::Index col) {
  return {v.data + row + col * v.stride, v.stride};
}
inline ConstColumnMajorView At(ConstColumnMajorView v, Eigen::Index row, Eigen::Index col) {
  return {v.data + row + col * v.stride, v.stride};
}

}  // namespace ddpd
