#pragma once
// Products with a short inner dimension (r = n, m or 2m, typically 1..8) and block loops for
// the structured backward pass, on raw column-major storage.
//
// Eigen's GEMM packs its operands, which costs more than the arithmetic when r is a few
// units, and its lazy product does not vectorise over rows for a runtime r. Long inner
// dimensions should use Eigen's GEMM instead (see UseSmallProduct).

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

// dst(rows x cols) += left(rows x r) * right(r x cols); dst must not overlap left or right.
void AddSmallProduct(ColumnMajorView dst, ConstColumnMajorView left, ConstColumnMajorView right,
                     Eigen::Index rows, Eigen::Index cols, Eigen::Index r);

// dst(rows x cols) = left(rows x r) * right(r x cols).
void SetSmallProduct(ColumnMajorView dst, ConstColumnMajorView left, ConstColumnMajorView right,
                     Eigen::Index rows, Eigen::Index cols, Eigen::Index r);

// Where the small product is used instead of Eigen's GEMM. Measured with callgrind on the
// paper CSTR (r = 2..4: the small product wins by far); beyond a few units GEMM's packing pays.
inline bool UseSmallProduct(Eigen::Index r) { return r <= 8; }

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
