#pragma once
// Products with a short inner dimension (r = n, m or 2m, typically 1..8) and block loops for
// the structured backward pass, on raw column-major storage.
//
// Eigen's GEMM packs its operands, which costs more than the arithmetic when r is a few
// units, and its lazy product does not vectorise over rows for a runtime r. Long inner
// dimensions should use Eigen's GEMM instead (see UseSmallProduct).

#include <type_traits>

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

// A right-hand operand: entry (p, c) at data[p * row_stride + c * col_stride], so that a
// transpose is a view, not a copy (only r coefficients are read per column of the product).
struct StridedView {
  const double* data;
  Eigen::Index row_stride;
  Eigen::Index col_stride;
  StridedView(const double* d, Eigen::Index rs, Eigen::Index cs) : data(d), row_stride(rs), col_stride(cs) {}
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

// Calls body(std::integral_constant<int, R>) with R = rows for the short row counts of the block
// loops below (rows = n there: 4 on the CSTR), so that their columns are unrolled instead of
// going through a vector loop's prologue and remainder every 4 entries; R = 0 otherwise.
template <typename Body>
inline void WithRowCount(Eigen::Index rows, Body&& body) {
  switch (rows) {
    case 1: return body(std::integral_constant<int, 1>());
    case 2: return body(std::integral_constant<int, 2>());
    case 3: return body(std::integral_constant<int, 3>());
    case 4: return body(std::integral_constant<int, 4>());
    case 6: return body(std::integral_constant<int, 6>());
    case 8: return body(std::integral_constant<int, 8>());
    default: return body(std::integral_constant<int, 0>());
  }
}

}  // namespace detail

// dst(rows x cols) += src(rows x cols), or += src^T with src cols x rows; and dst = 0. Eigen's
// block assignment re-derives alignment for every column, which dominates at 4-row blocks.
inline void AddBlock(ColumnMajorView dst, ConstColumnMajorView src, Eigen::Index rows,
                     Eigen::Index cols) {
  detail::WithRowCount(rows, [&](auto row_count) {
    constexpr int R = decltype(row_count)::value;
    const Eigen::Index r_count = R > 0 ? R : rows;
    for (Eigen::Index c = 0; c < cols; ++c) {
      double* __restrict d = dst.data + c * dst.stride;
      const double* __restrict s = src.data + c * src.stride;
      for (Eigen::Index r = 0; r < r_count; ++r) d[r] += s[r];
    }
  });
}

inline void AddTransposedBlock(ColumnMajorView dst, ConstColumnMajorView src, Eigen::Index rows,
                               Eigen::Index cols) {
  detail::WithRowCount(rows, [&](auto row_count) {
    constexpr int R = decltype(row_count)::value;
    const Eigen::Index r_count = R > 0 ? R : rows;
    for (Eigen::Index c = 0; c < cols; ++c) {
      double* __restrict d = dst.data + c * dst.stride;
      for (Eigen::Index r = 0; r < r_count; ++r) d[r] += src.data[c + r * src.stride];
    }
  });
}

inline void ZeroBlock(ColumnMajorView dst, Eigen::Index rows, Eigen::Index cols) {
  detail::WithRowCount(rows, [&](auto row_count) {
    constexpr int R = decltype(row_count)::value;
    const Eigen::Index r_count = R > 0 ? R : rows;
    for (Eigen::Index c = 0; c < cols; ++c)
      for (Eigen::Index r = 0; r < r_count; ++r) dst.data[r + c * dst.stride] = 0;
  });
}

// Pointer to entry (row, col) of a view.
inline ColumnMajorView At(ColumnMajorView v, Eigen::Index row, Eigen::Index col) {
  return {v.data + row + col * v.stride, v.stride};
}
inline ConstColumnMajorView At(ConstColumnMajorView v, Eigen::Index row, Eigen::Index col) {
  return {v.data + row + col * v.stride, v.stride};
}

}  // namespace ddpd
