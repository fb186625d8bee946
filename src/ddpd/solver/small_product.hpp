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

template <int R>
void AddSmallProductFixed(double* __restrict dst, Eigen::Index dst_stride,
                          const double* __restrict left, Eigen::Index left_stride,
                          const double* __restrict right, Eigen::Index right_stride,
                          Eigen::Index rows, Eigen::Index cols) {
  for (Eigen::Index c = 0; c < cols; ++c) {
    double* __restrict column = dst + c * dst_stride;
    const double* __restrict coefficient = right + c * right_stride;
    for (Eigen::Index row = 0; row < rows; ++row) {
      double sum = column[row];
      for (int p = 0; p < R; ++p) sum += left[p * left_stride + row] * coefficient[p];
      column[row] = sum;
    }
  }
}

inline void AddSmallProductRuntime(double* __restrict dst, Eigen::Index dst_stride,
                                   const double* __restrict left, Eigen::Index left_stride,
                                   const double* __restrict right, Eigen::Index right_stride,
                                   Eigen::Index rows, Eigen::Index cols, Eigen::Index r) {
  for (Eigen::Index c = 0; c < cols; ++c) {
    double* __restrict column = dst + c * dst_stride;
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

// dst(rows x cols) += left(rows x r) * right(r x cols); dst must not overlap left or right.
inline void AddSmallProduct(ColumnMajorView dst, ConstColumnMajorView left,
                            ConstColumnMajorView right, Eigen::Index rows, Eigen::Index cols,
                            Eigen::Index r) {
  using detail::AddSmallProductFixed;
  const auto d = dst.data;
  const auto ds = dst.stride;
  const auto l = left.data;
  const auto ls = left.stride;
  const auto rt = right.data;
  const auto rs = right.stride;
  switch (r) {
    case 0: return;
    case 1: return AddSmallProductFixed<1>(d, ds, l, ls, rt, rs, rows, cols);
    case 2: return AddSmallProductFixed<2>(d, ds, l, ls, rt, rs, rows, cols);
    case 3: return AddSmallProductFixed<3>(d, ds, l, ls, rt, rs, rows, cols);
    case 4: return AddSmallProductFixed<4>(d, ds, l, ls, rt, rs, rows, cols);
    case 6: return AddSmallProductFixed<6>(d, ds, l, ls, rt, rs, rows, cols);
    case 8: return AddSmallProductFixed<8>(d, ds, l, ls, rt, rs, rows, cols);
    default: return detail::AddSmallProductRuntime(d, ds, l, ls, rt, rs, rows, cols, r);
  }
}

// Pointer to entry (row, col) of a view.
inline ColumnMajorView At(ColumnMajorView v, Eigen::Index row, Eigen::Index col) {
  return {v.data + row + col * v.stride, v.stride};
}
inline ConstColumnMajorView At(ConstColumnMajorView v, Eigen::Index row, Eigen::Index col) {
  return {v.data + row + col * v.stride, v.stride};
}

}  // namespace ddpd
