// SPDX-License-Identifier: BSD-3-Clause
// Structured delayed backward pass (eq:coeffdelay, eq:valueupdatedelay).
//
// The value expansion V' at time i+1 (blocks V'_j, V'_{jl}, j,l = 0..k) is a ValueWindow
// (value_window.hpp): a ring of slots in which going from i+1 to i relabels V'_{j+1} as the
// start of Q_j without a copy, keeping the lower triangle in lags. Every buffer with (k+1)n rows
// below (y_, the panels of update_, q_wu_reg_) is laid out in the same slots.
//
// With A the active blocks of f and jac = [f_A f_u] (n x S, S = |A|n + m):
//   Y    = V'_{:,0} jac               ((k+1)n x S: every V'_{j0} f_l and V'_{j0} f_u)
//   Gram = jac^T V'_00 jac (+ V'_0 . f_zz for DDP)
// and then, in new logical indices, with [c] = 1 if c holds,
//   Q_jl += [l in A][j<k] V'_{j+1,0} f_l + [j in A][l<k] f_j^T V'_{0,l+1} + [j,l in A] Gram_jl
// i.e. one column slab and one row slab per active block (the rows of Y already sit in the
// relabelled slots), and the rank-2m value update V += K^T M + Q_wu K with M = Q_uu K + Q_uw
// (rank m where K^T M = 0: exact gain rows and mu = 0, control_step.hpp) on the kept blocks.
// Per step that is O(k n^2 S + k^2 n^2 m): inactive blocks cost nothing.
//
// The pass is compiled for every n <= kMaxFixedStates with m <= kMaxFixedControls (4 and 2:
// the shipped problems' sizes among them) and picked once per problem (MakeForSize), with a
// run-time-size fallback for any other: with compile-time n and m the blocks below (the
// window's and StateBlock's fixed-size maps: 4 x 4 additions, n x m panels) and the kernels'
// loops unroll instead of paying a loop set-up and an alignment check per block, which was much
// of a step's instructions at n = 4, m = 2. Every variant does the same operations on every
// entry in the same order, so all give the same bits where no multiply-add is fused (the
// portable build; with -march=native GCC fuses a * b + c where it can, and may fuse differently
// in each, and in one variant differently after an unrelated edit of the function: check
// edits here with scripts/compare_outputs.sh). The product kernels work on raw column-major
// storage (all (k+1)n-row buffers share the leading dimension size_).
//
// A cost that couples window blocks (WindowCost::coupling(): L_{x^j x^l}, j < l, and L_{x^j u},
// j >= 1) adds those terms to Q_lj and Q_ju in one more step, AddCostCoupling, taken only for
// such a cost: a separable cost runs exactly the block-diagonal steps above.

#include <vector>

#include "ddpd/solver/backward_pass.hpp"
#include "ddpd/solver/control_step.hpp"
#include "ddpd/solver/small_product.hpp"
#include "ddpd/solver/value_window.hpp"
#include "ddpd/solver/workspace_size.hpp"

namespace ddpd {
namespace {

using Index = Eigen::Index;

// A rows x cols block of a column-major matrix at (row, col), as a map of compile-time size
// Rows x Cols (Eigen::Dynamic for a run-time one).
template <int Rows, int Cols>
Eigen::Map<Eigen::Matrix<double, Rows, Cols>, 0, Eigen::OuterStride<>> BlockOf(Matrix& a, Index row,
                                                                               Index col,
                                                                               Index rows,
                                                                               Index cols) {
  return {a.data() + row + col * a.outerStride(), rows, cols,
          Eigen::OuterStride<>(a.outerStride())};
}
template <int Rows, int Cols>
Eigen::Map<const Eigen::Matrix<double, Rows, Cols>, 0, Eigen::OuterStride<>> BlockOf(
    const Matrix& a, Index row, Index col, Index rows, Index cols) {
  return {a.data() + row + col * a.outerStride(), rows, cols,
          Eigen::OuterStride<>(a.outerStride())};
}

// Block loops on column-major storage with distinct (restrict) operands, so that they vectorise
// without run-time overlap checks; inlined where rows or cols is a compile-time n or m.
// dst(rows x cols) += src.
inline void AddBlock(double* __restrict dst, Index dst_stride, const double* __restrict src,
                     Index src_stride, Index rows, Index cols) {
  for (Index c = 0; c < cols; ++c)
    for (Index r = 0; r < rows; ++r) dst[r + c * dst_stride] += src[r + c * src_stride];
}
// dst(rows x cols) += scale * src.
inline void AddScaledBlock(double* __restrict dst, Index dst_stride, double scale,
                           const double* __restrict src, Index src_stride, Index rows, Index cols) {
  for (Index c = 0; c < cols; ++c)
    for (Index r = 0; r < rows; ++r) dst[r + c * dst_stride] += scale * src[r + c * src_stride];
}
// dst(rows x cols) += src^T, src cols x rows.
inline void AddTransposedBlock(double* __restrict dst, Index dst_stride,
                               const double* __restrict src, Index src_stride, Index rows,
                               Index cols) {
  for (Index c = 0; c < cols; ++c)
    for (Index r = 0; r < rows; ++r) dst[r + c * dst_stride] += src[c + r * src_stride];
}
// dst(rows x cols) = src^T, src cols x rows.
inline void CopyTransposedBlock(double* __restrict dst, Index dst_stride,
                                const double* __restrict src, Index src_stride, Index rows,
                                Index cols) {
  for (Index c = 0; c < cols; ++c)
    for (Index r = 0; r < rows; ++r) dst[r + c * dst_stride] = src[c + r * src_stride];
}
// dst(rows) = left(rows x r) v, left with leading dimension left_stride: each entry summed from
// 0 in the order p = 0..r-1 (as the small product does). Called with compile-time rows and r
// (n or m), it unrolls into a few vector multiply-adds.
inline void SetProductWithVector(double* __restrict dst, const double* __restrict left,
                                 Index left_stride, const double* __restrict v, Index rows,
                                 Index r) {
  for (Index row = 0; row < rows; ++row) {
    double sum = 0.0;
    for (Index p = 0; p < r; ++p) sum += left[row + p * left_stride] * v[p];
    dst[row] = sum;
  }
}
// The same for compile-time Rows (2, 4 or 8) and R: one vector of Rows lanes, R multiply-adds
// (each lane in the same order as above).
template <int Rows, int R>
inline void SetProductWithVectorFixed(double* __restrict dst, const double* __restrict left,
                                      Index left_stride, const double* __restrict v) {
  using Lanes = detail::Lanes<Rows>;
  typename Lanes::type sum = {}, column;
  for (int p = 0; p < R; ++p) {
    Lanes::Load(column, left + p * left_stride);
    sum += column * v[p];
  }
  Lanes::Store(dst, sum);
}
inline void CopyRange(double* __restrict dst, const double* __restrict src, Index count) {
  for (Index e = 0; e < count; ++e) dst[e] = src[e];
}
// N, M > 0: compiled for n = N, m = M; N = M = 0: any n, m.
template <int N, int M>
class StructuredBackwardPass final : public BackwardPass {
 public:
  StructuredBackwardPass(const Problem& problem, std::unique_ptr<ControlStep> control_step);
  bool ComputePolicy(const Trajectory& nominal, const std::vector<Matrix>& jacobians,
                     const BackwardPassSettings& settings, Policy& policy,
                     ExpectedReduction& expected) override;
  void Reset() override { control_step_->Reset(); }

 private:
  static constexpr bool kFixed = N > 0;
  static_assert((N > 0) == (M > 0), "both sizes fixed or both run-time");
  int n() const { return kFixed ? N : n_; }
  int m() const { return kFixed ? M : m_; }
  static constexpr int kN = kFixed ? N : Eigen::Dynamic, kM = kFixed ? M : Eigen::Dynamic;
  // The n x n, n x m and m x m blocks of a matrix at (row, col), of compile-time size where n
  // and m are.
  template <typename Mat>
  auto StateBlock(Mat& a, Index row, Index col) const {
    return BlockOf<kN, kN>(a, row, col, n(), n());
  }
  template <typename Mat>
  auto StateControlBlock(Mat& a, Index row, Index col) const {
    return BlockOf<kN, kM>(a, row, col, n(), m());
  }
  template <typename Mat>
  auto ControlBlock(Mat& a, Index row, Index col) const {
    return BlockOf<kM, kM>(a, row, col, m(), m());
  }
  int slot(int j) const { return value_.slot(j); }
  int logical(int physical) const { return value_.logical(physical); }
  // dst(rows) = left(rows x n) v for rows = n or m: a fixed-size vector where that size is 2,
  // 4 or 8.
  template <int Rows>
  void SetChunk(double* dst, const double* left, Index left_stride, const double* v) const {
    if constexpr (kFixed && (Rows == 2 || Rows == 4 || Rows == 8))
      SetProductWithVectorFixed<Rows, N>(dst, left, left_stride, v);
    else
      SetProductWithVector(dst, left, left_stride, v, Rows, n());
  }
  void SetStateChunk(double* dst, const double* left, Index left_stride, const double* v) const {
    if constexpr (kFixed)
      SetChunk<N>(dst, left, left_stride, v);
    else
      SetProductWithVector(dst, left, left_stride, v, n(), n());
  }
  void SetControlChunk(double* dst, const double* left, Index left_stride, const double* v) const {
    if constexpr (kFixed)
      SetChunk<M>(dst, left, left_stride, v);
    else
      SetProductWithVector(dst, left, left_stride, v, m(), n());
  }
  template <typename Fn>
  void ForSlots(int first, int last, Fn&& fn) const {
    value_.ForSlots(first, last, std::forward<Fn>(fn));
  }
  void InitializeTerminal(const Trajectory& nominal);
  void ComputeY(const Matrix& jac, int column_slot);
  void ComputeGram(const Matrix& jac, int row_slot);
  void UpdateValueHessian(bool full);
  void UpdateValueHessianFixed(FixedColumnsProductFunction product);
  // Adds the cost's cross-block terms in cost_ (its coupling()) to V (the Q being formed):
  // L_{x^j x^l} to the kept block (l, j), and L_{x^j u} to Q_ju. Out of line, so that the
  // separable path's code is the same with or without it.
  void AddCostCoupling(const CostCoupling& coupling);
  // The three s x m panels of update_: Q_wu, K^T, M^T (see UpdateValueHessian).
  double* q_wu() { return update_.data(); }
  double* gains_t() { return update_.data() + m() * size_; }
  double* m_t() { return update_.data() + 2 * m() * size_; }

  const Problem& problem_;
  const std::vector<int>& active_;
  int n_, m_, k_, blocks_, size_, stacked_;
  std::unique_ptr<ModelScratch> scratch_;
  CostScratches cost_scratch_;
  std::unique_ptr<ControlStep> control_step_;
  CostDerivatives cost_;
  std::vector<char> stage_hessian_block_;  // the stage cost's HasStateHessianBlock(j)
  bool stage_coupled_ = false;             // the stage cost declares cross-block terms
  ValueWindow<N> value_;                   // V' before a step, V after it
  Vector lambda_;                          // V'_0
  Matrix y_;                               // V'_{:,0} jac, physical rows
  Matrix gram_;                            // jac^T V'_00 jac + contraction
  Matrix contraction_;
  Matrix jac_t_;     // jac^T
  Matrix jac_t_fu_;  // jac^T f_u, for state regularisation
  Vector q_u_;
  Matrix q_uu_, q_uu_reg_;
  Matrix q_wu_reg_;  // physical rows
  Vector d_, quu_d_plus_qu_;
  // [Q_wu  K^T  M^T], (k+1)n x 3m, physical rows, M = Q_uu K + Q_uw: the value update
  // [Q_wu K^T] [K^T M^T]^T reads two adjacent panel pairs, so nothing is transposed.
  Matrix update_;
  Eigen::SelfAdjointEigenSolver<Matrix> eigen_;  // for settings.q_uu_condition
  // The value update's block-column kernel for inner size 2m and m (small_product.hpp), looked
  // up once: null where n or m has none (then the run-time-size product).
  FixedColumnsProductFunction full_update_ = nullptr, gains_update_ = nullptr;
};

template <int N, int M>
StructuredBackwardPass<N, M>::StructuredBackwardPass(const Problem& problem,
                                                     std::unique_ptr<ControlStep> control_step)
    : problem_(problem),
      active_(problem.dynamics->active_blocks()),
      n_(problem.state_dim()),
      m_(problem.control_dim()),
      k_(problem.num_delays()),
      blocks_(k_ + 1),
      size_(blocks_ * n_),
      stacked_(problem.dynamics->stacked_dim()),
      scratch_(problem.dynamics->CreateScratch()),
      cost_scratch_(problem),
      control_step_(std::move(control_step)),
      stage_hessian_block_(blocks_),
      value_(n_, blocks_),
      lambda_(n_),
      y_(size_, stacked_),
      gram_(stacked_, stacked_),
      contraction_(stacked_, stacked_),
      jac_t_(stacked_, n_),
      jac_t_fu_(stacked_, m_),
      q_u_(m_),
      q_uu_(m_, m_),
      q_uu_reg_(m_, m_),
      q_wu_reg_(size_, m_),
      d_(m_),
      quu_d_plus_qu_(m_),
      update_(size_, 3 * m_),
      eigen_(m_) {
  cost_.Resize(n_, m_, blocks_);
  cost_.FitCoupling(n_, m_, problem.stage_cost->coupling());
  cost_.FitCoupling(n_, m_, problem.terminal_cost->coupling());
  stage_coupled_ = !problem.stage_cost->coupling().empty();
  if (kFixed) {
    full_update_ = SelectFixedColumnsProduct(N, 2 * M);
    gains_update_ = SelectFixedColumnsProduct(N, M);
  }
}

}  // namespace

// The constructor's buffers above: the ValueWindow s x s and s, lambda_ n, y_ s x S, gram_ and
// contraction_ S x S, jac_t_ S x n, jac_t_fu_ S x m, q_u_, d_, quu_d_plus_qu_ m, q_uu_ and
// q_uu_reg_ m x m, q_wu_reg_ s x m, update_ s x 3m; the flags of stage_hessian_block_; the
// eigen solver's m x m and three m; and the cost derivatives (not counted: a coupled cost's few
// cross blocks, n x n and n x m each).
WorkspaceSize StructuredBackwardPassWorkspace(const SolverDimensions& d) {
  const double n = d.n, m = d.m, s = d.window(), S = d.stacked();
  return WorkspaceSize{s * s + s + n + s * S + 2 * S * S + S * n + S * m + 3 * m + 2 * m * m +
                           s * m + 3 * s * m + m * m + 3 * m,
                       d.k + 1, 20} +
         CostDerivativesWorkspace(d);
}

namespace {

template <int N, int M>
void StructuredBackwardPass<N, M>::InitializeTerminal(const Trajectory& nominal) {
  problem_.terminal_cost->Derivatives(nominal.window(problem_.horizon), Vector(), cost_,
                                      cost_scratch_.terminal.get());
  value_.Reset();
  for (int j = 0; j < blocks_; ++j) {
    value_.gradient(j) = cost_.state_gradient.col(j);
    if (problem_.terminal_cost->HasStateHessianBlock(j))
      value_.hessian(j, j) = cost_.state_hessian.middleCols(j * n_, n_);
  }
  if (!problem_.terminal_cost->coupling().empty())
    AddCostCoupling(problem_.terminal_cost->coupling());
}

template <int N, int M>
[[gnu::noinline]] void StructuredBackwardPass<N, M>::AddCostCoupling(const CostCoupling& coupling) {
  const auto& pairs = coupling.state_pairs;
  for (size_t p = 0; p < pairs.size(); ++p)
    value_.hessian(pairs[p].second, pairs[p].first) +=
        StateBlock(cost_.pair_hessian, 0, static_cast<Index>(p) * n()).transpose();
  const auto& blocks = coupling.control_blocks;
  for (size_t q = 0; q < blocks.size(); ++q)
    StateControlBlock(update_, value_.row(blocks[q]), 0) +=
        StateControlBlock(cost_.block_cross_hessian, 0, static_cast<Index>(q) * m());
}

// y_ = V'_{:,0} jac, V'_{:,0} being the whole physical column block column_slot. Its diagonal
// block is made exactly symmetric first: the updates write both of its triangles, in
// different rounding orders.
template <int N, int M>
void StructuredBackwardPass<N, M>::ComputeY(const Matrix& jac, int column_slot) {
  double* diagonal = value_.hessian_slots().data() + column_slot * n() * (size_ + 1);
  for (int c = 1; c < n(); ++c)
    for (int r = 0; r < c; ++r) diagonal[r + c * size_] = diagonal[c + r * size_];
  const auto column = value_.hessian_slots().middleCols(column_slot * n_, n_);
  if (UseSmallProduct(n_)) {
    SetSmallProduct(ViewOf(y_), ViewOf(column), ViewOf(jac), size_, stacked_, n_);
  } else {
    y_.noalias() = column * jac;
  }
}

// gram_ = jac^T (V'_00 jac), symmetric: for short n the dot products of inner size n on the
// lower triangle, mirrored (each entry summed from 0 in the order p = 0..n-1, as the small
// product does); for long n (the RNN, n = 32) Eigen's blocked product on the lower triangle,
// since the plain dot products do not vectorise (no reassociation without -ffast-math).
template <int N, int M>
void StructuredBackwardPass<N, M>::ComputeGram(const Matrix& jac, int row_slot) {
  if (!UseSmallProduct(n_)) {
    gram_.template triangularView<Eigen::Lower>() =
        jac.transpose() * y_.middleRows(row_slot * n_, n_);
    for (int b = 1; b < stacked_; ++b)
      for (int a = 0; a < b; ++a) gram_(a, b) = gram_(b, a);
    return;
  }
  // jac^T first; then each column of the lower triangle, from the start of the n-row chunk
  // (active block) or m-row chunk (control) that holds its diagonal entry, one fixed-size
  // chunk at a time (the few entries above the diagonal this computes are overwritten by the
  // mirror below).
  double* __restrict jac_t = jac_t_.data();
  CopyTransposedBlock(jac_t, stacked_, jac.data(), jac.outerStride(), stacked_, n());
  const double* __restrict y0 = y_.data() + row_slot * n();
  const int u_col = stacked_ - m();
  for (int b = 0; b < stacked_; ++b) {
    double* __restrict column = gram_.data() + b * stacked_;
    const double* yb = y0 + b * size_;
    for (int a = b < u_col ? b / n() * n() : u_col; a < u_col; a += n())
      SetStateChunk(column + a, jac_t + a, stacked_, yb);
    SetControlChunk(column + u_col, jac_t + u_col, stacked_, yb);
  }
  double* g = gram_.data();
  for (int b = 1; b < stacked_; ++b)  // exactly symmetric
    for (int a = 0; a < b; ++a) g[a + b * stacked_] = g[b + a * stacked_];
}

// V_jl += K_j^T M_l + Q_ju K_l on the kept blocks, as one product of inner size 2m:
// [Q_wu K^T] [K^T M^T]^T. When full is false the caller knows K^T M = 0 (control_step.hpp),
// and the update is Q_wu K alone.
template <int N, int M>
void StructuredBackwardPass<N, M>::UpdateValueHessian(bool full) {
  if (full) {
    // M^T = Q_wu + K^T Q_uu^T, each entry from Q_wu in the order p = 0..m-1.
    const double* __restrict q = q_wu();
    const double* __restrict kt = gains_t();
    const double* __restrict quu = q_uu_.data();
    double* __restrict mt = m_t();
    for (int c = 0; c < m(); ++c)  // column c of M^T: Q_wu + K^T times row c of Q_uu
      for (Index r = 0; r < size_; ++r) {
        double sum = q[r + c * size_];
        for (int p = 0; p < m(); ++p) sum += kt[r + p * size_] * quu[c + p * m()];
        mt[r + c * size_] = sum;
      }
  }
  if constexpr (kFixed) {
    if (full ? full_update_ : gains_update_) {
      UpdateValueHessianFixed(full ? full_update_ : gains_update_);
      return;
    }
  }
  const Index inner = full ? 2 * m() : m();
  const auto h = ViewOf(value_.hessian_slots());
  const ConstColumnMajorView u = ViewOf(update_);
  for (int column = 0; column < blocks_; ++column) {
    const Index c0 = slot(column) * n();
    const StridedView right = TransposeOf(At(u, c0, m()));
    ForSlots(column, k_, [&](int first, int count) {
      const Index r0 = first * n();
      AddSmallProduct(At(h, r0, c0), At(u, r0, 0), right, count * n(), n(), inner);
    });
  }
}

// The same through the fixed-size block-column kernel (n columns, inner 2m or m): one call
// per block column and wrap, its coefficients loaded once.
template <int N, int M>
void StructuredBackwardPass<N, M>::UpdateValueHessianFixed(FixedColumnsProductFunction product) {
  const Index ld = size_;
  double* const h = value_.hessian_slots().data();
  const double* const u = update_.data();
  for (int column = 0; column < blocks_; ++column) {
    const Index c0 = slot(column) * N;
    const double* right = u + c0 + M * ld;  // right(p, c) = [K^T M^T](c0 + c, p)
    ForSlots(column, k_, [&](int first, int count) {
      const Index r0 = first * N;
      product(h + r0 + c0 * ld, ld, u + r0, ld, right, ld, 1, Index{count} * N);
    });
  }
}

template <int N, int M>
bool StructuredBackwardPass<N, M>::ComputePolicy(const Trajectory& nominal,
                                                 const std::vector<Matrix>& jacobians,
                                                 const BackwardPassSettings& settings,
                                                 Policy& policy, ExpectedReduction& expected) {
  const int n = this->n(), m = this->m();
  const int num_active = static_cast<int>(active_.size());
  const int u_col = num_active * n;  // where f_u starts in jac
  const Index ld = size_;            // of the window's buffers, y_, update_, q_wu_reg_
  expected = ExpectedReduction();
  for (int j = 0; j < blocks_; ++j)
    stage_hessian_block_[j] = problem_.stage_cost->HasStateHessianBlock(j);
  InitializeTerminal(nominal);
  if (settings.q_uu_condition) *settings.q_uu_condition = 0;

  double* const grad = value_.gradient_slots().data();
  double* const q_wu = this->q_wu();
  double* const gains_t = this->gains_t();
  double* const q_wu_reg = q_wu_reg_.data();
  for (int i = problem_.horizon - 1; i >= 0; --i) {
    const Matrix& jac = jacobians[i];
    const auto f_u = jac.rightCols(m_);
    const WindowView w = nominal.window(i);
    const auto u = nominal.controls.col(i);

    // Everything that reads V'_{:,0} first.
    const int old_zero = slot(0);
    lambda_ = value_.gradient(0);
    ComputeY(jac, old_zero);
    ComputeGram(jac, old_zero);
    if (settings.method == Method::kDdp) {
      problem_.dynamics->HessianContraction(w, u, lambda_, contraction_, scratch_.get());
      gram_ += contraction_;
    }

    // Relabel: new lag j < k is old lag j + 1; the new lag k, cleared, takes the slot of V'_0
    // (in y_ too).
    value_.Shift();
    typename ValueWindow<N>::Rows(y_.data() + value_.row(k_), n, stacked_, Eigen::OuterStride<>(ld))
        .setZero();

    problem_.stage_cost->Derivatives(w, u, cost_, cost_scratch_.stage.get());

    // Q_j = L_j + f_j^T V'_0 + [j<k] V'_{j+1}   (the last term is already in place)
    for (int j = 0; j <= k_; ++j) value_.gradient(j) += cost_.state_gradient.col(j);
    for (int a = 0; a < num_active; ++a)
      value_.gradient(active_[a]).noalias() +=
          jac.middleCols(a * n_, n_).transpose().lazyProduct(lambda_);
    q_u_ = cost_.control_gradient;
    q_u_.noalias() += f_u.transpose().lazyProduct(lambda_);
    ControlBlock(q_uu_, 0, 0) = ControlBlock(cost_.control_hessian, 0, 0);
    ControlBlock(q_uu_, 0, 0) += ControlBlock(gram_, u_col, u_col);

    // Q_ju = L_ju + [j in A] (f_j^T V'_00 f_u + V'_0 . f_ju) + [j<k] V'_{j+1,0} f_u
    update_.leftCols(m_) = y_.middleCols(u_col, m_);
    for (int a = 0; a < num_active; ++a)
      StateControlBlock(update_, value_.row(active_[a]), 0) +=
          StateControlBlock(gram_, a * n, u_col);
    StateControlBlock(update_, value_.row(0), 0) += StateControlBlock(cost_.cross_hessian, 0, 0);

    // Q_jl on the kept blocks: the shifted V' is in place; add the slabs (column l from row l
    // on, row j up to column j, in at most two contiguous pieces of slots each), the active Gram
    // blocks and L_jj. Row k of y_ is zero.
    double* const hess = value_.hessian_slots().data();
    const double* const y = y_.data();
    for (int a = 0; a < num_active; ++a) {
      const int j = active_[a];
      const int s = slot(j);
      ForSlots(j, k_, [&](int first, int count) {
        AddBlock(hess + first * n + s * n * ld, ld, y + first * n + a * n * ld, ld,
                 Index{count} * n, n);
      });
      ForSlots(0, std::min(j, k_ - 1), [&](int first, int count) {
        AddTransposedBlock(hess + s * n + first * n * ld, ld, y + first * n + a * n * ld, ld, n,
                           Index{count} * n);
      });
    }
    for (int a = 0; a < num_active; ++a)
      for (int b = 0; b < num_active; ++b)
        if (active_[a] >= active_[b])
          value_.hessian(active_[a], active_[b]) += StateBlock(gram_, a * n, b * n);
    for (int j = 0; j < blocks_; ++j)
      if (stage_hessian_block_[j])
        value_.hessian(j, j) += StateBlock(cost_.state_hessian, 0, j * n);
    if (stage_coupled_) AddCostCoupling(problem_.stage_cost->coupling());

    // Regularise and factor.
    CopyRange(q_uu_reg_.data(), q_uu_.data(), m * m);
    CopyRange(q_wu_reg, q_wu, ld * m);
    if (settings.mu > 0 && settings.regularization == RegularizationType::kState) {
      // f_z^T f_u: the mu I on V'_00 (for short n each entry summed from 0 in the order
      // p = 0..n-1, as the small product does; for long n Eigen's product).
      double* ff = jac_t_fu_.data();
      if (UseSmallProduct(n)) {
        // jac_t_ is current: ComputeGram set it for short n.
        const double* f_u_data = jac.data() + u_col * jac.outerStride();
        for (int c = 0; c < m; ++c) {
          const double* f_uc = f_u_data + c * jac.outerStride();
          for (int a = 0; a < u_col; a += n)
            SetStateChunk(ff + a + c * stacked_, jac_t_.data() + a, stacked_, f_uc);
          SetControlChunk(ff + u_col + c * stacked_, jac_t_.data() + u_col, stacked_, f_uc);
        }
      } else {
        jac_t_fu_.noalias() = jac.transpose() * f_u;
      }
      const double mu = settings.mu;
      AddScaledBlock(q_uu_reg_.data(), m, mu, ff + u_col, stacked_, m, m);
      for (int a = 0; a < num_active; ++a)
        AddScaledBlock(q_wu_reg + slot(active_[a]) * n, ld, mu, ff + a * n, stacked_, n, m);
    } else if (settings.mu > 0 && settings.regularization == RegularizationType::kControl) {
      q_uu_reg_.diagonal().array() += settings.mu;
    }
    // d and K^T = -Q~_wu Q~_uu^{-1} (one small product over the (k+1)n rows for the default step).
    control_step_->BeginStep(i, u);
    const ControlStepResult step =
        control_step_->Compute(q_uu_reg_, q_u_, q_wu_reg_, d_, update_.middleCols(m_, m_));
    if (!step.defined) return false;
    if (settings.q_uu_condition)
      *settings.q_uu_condition =
          std::max(*settings.q_uu_condition, ConditionNumber(q_uu_reg_, eigen_));

    expected.linear += d_.dot(q_u_);
    quu_d_plus_qu_.noalias() = q_uu_.lazyProduct(d_);
    expected.quadratic += 0.5 * d_.dot(quu_d_plus_qu_);
    quu_d_plus_qu_ += q_u_;

    // V_j = Q_j + K_j^T (Q_uu d + Q_u) + Q_ju d;  V_jl = Q_jl + K_j^T M_l + Q_ju K_l
    // (each entry of V_j: first the K^T terms, then the Q_ju ones, p = 0..m-1 in each).
    {
      const double* __restrict kt = gains_t;
      const double* __restrict qw = q_wu;
      const double* __restrict v = quu_d_plus_qu_.data();
      const double* __restrict dd = d_.data();
      double* __restrict g = grad;
      for (Index r = 0; r < size_; ++r) {
        double sum = g[r];
        for (int p = 0; p < m; ++p) sum += kt[r + p * ld] * v[p];
        for (int p = 0; p < m; ++p) sum += qw[r + p * ld] * dd[p];
        g[r] = sum;
      }
    }
    // K^T M vanishes only if the step's gain rows are exact (control_step.hpp) and Q~ = Q;
    // mu > 0 is taken as "Q~ differs from Q" for every regularisation type (the solver never
    // sets mu > 0 with type none), which only ever keeps the always-valid full form.
    UpdateValueHessian(!(step.gain_rows_exact && settings.mu == 0));

    for (int r = 0; r < m; ++r) {
      policy.feedforward(r, i) = d_[r];
      policy.control_gradient(r, i) = q_u_[r];
    }
    Matrix& gains = policy.gains[i];  // m x (k+1)n, logical column order
    const Index gains_stride = gains.outerStride();
    ForSlots(0, k_, [&](int first, int count) {
      CopyTransposedBlock(gains.data() + logical(first) * n * gains_stride, gains_stride,
                          gains_t + first * n, ld, m, Index{count} * n);
    });
  }
  return true;
}

// The largest n and m compiled as fixed sizes: the fixed-size loops pay off for blocks of a few
// units (a 4 x 4 block is a few vector additions), each size is another copy of the pass, and
// the small products have fixed kernels up to n = 4 (small_product.hpp).
constexpr int kMaxFixedStates = 4, kMaxFixedControls = 2;

// The pass for the problem's (n, m), looked for among the fixed sizes from (N, M) on, in the
// order (1, 1), (1, 2), ..., (kMaxFixedStates, kMaxFixedControls); the run-time-size pass past
// the last.
template <int N, int M>
std::unique_ptr<BackwardPass> MakeForSize(const Problem& problem,
                                          std::unique_ptr<ControlStep> control_step) {
  if constexpr (N > kMaxFixedStates) {
    return std::make_unique<StructuredBackwardPass<0, 0>>(problem, std::move(control_step));
  } else if constexpr (M > kMaxFixedControls) {
    return MakeForSize<N + 1, 1>(problem, std::move(control_step));
  } else {
    if (problem.state_dim() == N && problem.control_dim() == M)
      return std::make_unique<StructuredBackwardPass<N, M>>(problem, std::move(control_step));
    return MakeForSize<N, M + 1>(problem, std::move(control_step));
  }
}

}  // namespace

std::unique_ptr<BackwardPass> MakeStructuredBackwardPass(
    const Problem& problem, std::unique_ptr<ControlStep> control_step) {
  if (!control_step) control_step = MakeInverseControlStep(problem.control_dim());
  return MakeForSize<1, 1>(problem, std::move(control_step));
}

}  // namespace ddpd
