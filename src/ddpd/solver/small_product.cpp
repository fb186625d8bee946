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
    case 1: return FixedProduct<1, kAccumulate>(d, ds, l, ls, rt, rs, rc, rows, cols);
    case 2: return FixedProduct<2, kAccumulate>(d, ds, l, ls, rt, rs, rc, rows, cols);
    case 3: return FixedProduct<3, kAccumulate>(d, ds, l, ls, rt, rs, rc, rows, cols);
    case 4: return FixedProduct<4, kAccumulate>(d, ds, l, ls, rt, rs, rc, rows, cols);
    case 6: return FixedProduct<6, kAccumulate>(d, ds, l, ls, rt, rs, rc, rows, cols);
    case 8: return FixedProduct<8, kAccumulate>(d, ds, l, ls, rt, rs, rc, rows, cols);
    default: return RuntimeProduct<kAccumulate>(d, ds, l, ls, rt, rs, rc, rows, cols, r);
  }
}

// AddSmallProductOnBlocks; each entry sums in FixedProduct's order (start value, then p = 0..R-1).
template <int R>
__attribute__((always_inline)) inline void FixedBlocksProduct(
    double* __restrict dst, Index dst_stride, const double* __restrict left, Index left_stride,
    const double* __restrict right, Index right_row_stride, Index right_col_stride,
    const ColumnBlockRanges* blocks, int num_blocks, Index block_cols) {
  for (int b = 0; b < num_blocks; ++b) {
    const ColumnBlockRanges& block = blocks[b];
    for (Index c = block.column; c < block.column + block_cols; ++c) {
      double* __restrict column = dst + c * dst_stride;
      double coefficient[R];
      for (int p = 0; p < R; ++p) coefficient[p] = right[c * right_col_stride + p * right_row_stride];
      for (int range = 0; range < block.num_ranges; ++range) {
        const Index end = block.ranges[range].first + block.ranges[range].count;
        for (Index row = block.ranges[range].first; row < end; ++row) {
          double sum = column[row];
          for (int p = 0; p < R; ++p) sum += left[p * left_stride + row] * coefficient[p];
          column[row] = sum;
        }
      }
    }
  }
}

__attribute__((always_inline)) inline void BlocksProduct(ColumnMajorView dst, ConstColumnMajorView left,
                                                         StridedView right, const ColumnBlockRanges* blocks,
                                                         int num_blocks, Index block_cols, Index r) {
  const auto d = dst.data;
  const auto ds = dst.stride;
  const auto l = left.data;
  const auto ls = left.stride;
  const auto rt = right.data;
  const auto rs = right.row_stride;
  const auto rc = right.col_stride;
  switch (r) {
    case 1: return FixedBlocksProduct<1>(d, ds, l, ls, rt, rs, rc, blocks, num_blocks, block_cols);
    case 2: return FixedBlocksProduct<2>(d, ds, l, ls, rt, rs, rc, blocks, num_blocks, block_cols);
    case 4: return FixedBlocksProduct<4>(d, ds, l, ls, rt, rs, rc, blocks, num_blocks, block_cols);
    default:  // other inner sizes: one product per piece
      for (int b = 0; b < num_blocks; ++b)
        for (int range = 0; range < blocks[b].num_ranges; ++range) {
          const Index r0 = blocks[b].ranges[range].first, c0 = blocks[b].column;
          Product<true>({d + r0 + c0 * ds, ds}, {l + r0, ls}, {rt + c0 * rc, rs, rc},
                        blocks[b].ranges[range].count, block_cols, r);
        }
  }
}

using BlocksFunction = void (*)(ColumnMajorView, ConstColumnMajorView, StridedView,
                                const ColumnBlockRanges*, int, Index, Index);

void BaselineBlocksProduct(ColumnMajorView dst, ConstColumnMajorView left, StridedView right,
                           const ColumnBlockRanges* blocks, int num_blocks, Index block_cols, Index r) {
  BlocksProduct(dst, left, right, blocks, num_blocks, block_cols, r);
}

using ProductFunction = void (*)(ColumnMajorView, ConstColumnMajorView, StridedView,
                                 Index, Index, Index);

template <bool kAccumulate>
void BaselineProduct(ColumnMajorView dst, ConstColumnMajorView left, StridedView right,
                     Index rows, Index cols, Index r) {
  Product<kAccumulate>(dst, left, right, rows, cols, r);
}

#if defined(__x86_64__) && defined(__GNUC__)
template <bool kAccumulate>
__attribute__((target("avx2"))) void Avx2Product(ColumnMajorView dst, ConstColumnMajorView left,
                                                 StridedView right, Index rows,
                                                 Index cols, Index r) {
  Product<kAccumulate>(dst, left, right, rows, cols, r);
}

template <bool kAccumulate>
ProductFunction SelectProduct() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") ? &Avx2Product<kAccumulate> : &BaselineProduct<kAccumulate>;
}

__attribute__((target("avx2"))) void Avx2BlocksProduct(ColumnMajorView dst, ConstColumnMajorView left,
                                                       StridedView right, const ColumnBlockRanges* blocks,
                                                       int num_blocks, Index block_cols, Index r) {
  BlocksProduct(dst, left, right, blocks, num_blocks, block_cols, r);
}

BlocksFunction SelectBlocksProduct() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2") ? &Avx2BlocksProduct : &BaselineBlocksProduct;
}
#else
BlocksFunction SelectBlocksProduct() { return &BaselineBlocksProduct; }

template <bool kAccumulate>
ProductFunction SelectProduct() {
  return &BaselineProduct<kAccumulate>;
}
#endif

}  // namespace

void AddSmallProduct(ColumnMajorView dst, ConstColumnMajorView left, StridedView right,
                     Index rows, Index cols, Index r) {
  static const ProductFunction product = SelectProduct<true>();
  product(dst, left, right, rows, cols, r);
}

void SetSmallProduct(ColumnMajorView dst, ConstColumnMajorView left, StridedView right,
                     Index rows, Index cols, Index r) {
  static const ProductFunction product = SelectProduct<false>();
  product(dst, left, right, rows, cols, r);
}

void AddSmallProductOnBlocks(ColumnMajorView dst, ConstColumnMajorView left, StridedView right,
                             const ColumnBlockRanges* blocks, int num_blocks, Index block_cols,
                             Index r) {
  static const BlocksFunction product = SelectBlocksProduct();
  product(dst, left, right, blocks, num_blocks, block_cols, r);
}

}  // namespace ddpd
