// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A hash-consed expression DAG: every distinct (operation, operands) exists once, so a
// subexpression written twice (the CSTR's reaction rate in two equations), and every
// derivative of it, is one node and is evaluated once. Building a node folds constants and
// applies the identities that keep derivatives small (x + 0, x * 1, x * 0, x - x, --x, x^1).
// Operands always have smaller ids than the node, so ascending id order is a topological
// order: derivatives and substitutions are forward sweeps (no recursion, so a deep expression
// cannot overflow the stack).
//
// x * 0 = 0 and x - x = 0 are applied symbolically, as every computer algebra system does:
// where x is infinite or NaN at run time the compiled program gives 0 there, not NaN.

#include <cstddef>
#include <cstdint>
#include <unordered_map>
#include <utility>
#include <vector>

namespace ddpd::expr {

enum class Op : std::uint8_t {
  kConst,  // c
  kVar,    // symbol a
  kAdd,
  kSub,
  kMul,
  kDiv,
  kNeg,
  kPowConst,  // a ^ c (constant exponent)
  kPow,       // a ^ b
  kSin,
  kCos,
  kTan,
  kExp,
  kLog,
  kSqrt,
  kTanh,
  kSinh,
  kCosh,
  kAtan,
  kAtan2,  // atan2(a, b)
  // Interpolation between window slots (delays that are not whole or that vary): the weight
  // of a slot as a function of x = s - slot (s the delay in steps); c = 4 kind + order, kind 0
  // the linear hat max(0, 1 - |x|), 1 the Catmull-Rom kernel, order the derivative in x.
  kKernel,
  kClamp,    // min(max(a, 0), c): a delay kept inside the window
  kClampIn,  // d kClamp / da: 1 for 0 <= a < c, else 0
};

// c of a kKernel node.
constexpr double KernelCode(int kind, int order) { return 4.0 * kind + order; }

struct Node {
  Op op = Op::kConst;
  int a = -1, b = -1;  // operands (kVar: a is the symbol)
  double c = 0;        // kConst: value; kPowConst: exponent; kKernel: code; kClamp(In): bound
};

// The value of op applied to numbers (used for folding and by the evaluator).
double Apply(Op op, double a, double b, double c);

// Thrown when building a graph needs more than its budget of operations (see Graph::work).
struct GraphTooLarge {
  long budget;
};

class Graph {
 public:
  // budget: the most work units this graph may perform (one per node construction request,
  // ten per new node, one per node visited by a sweep); bounds the time a pathological
  // specification can take to compile (e.g. the dense Hessian of a product of hundreds of lags).
  // Measured on a loaded 2-core machine: 20M units took 2.5 s of CPU (hash lookups in a large table
  // miss the cache), so the default is a few seconds at most; the paper CSTR as rk4 needs
  // about 0.05M.
  explicit Graph(long budget = kDefaultBudget);
  static constexpr long kDefaultBudget = 50000000;
  long work() const { return work_; }

  int Constant(double value);
  int Variable(int symbol);
  // Any operation; a binary op uses a and b, a unary one a, kPowConst, kKernel and kClamp(In)
  // a and c.
  int Make(Op op, int a, int b = -1, double c = 0);
  int Add(int a, int b) { return Make(Op::kAdd, a, b); }
  int Sub(int a, int b) { return Make(Op::kSub, a, b); }
  int Mul(int a, int b) { return Make(Op::kMul, a, b); }
  int Div(int a, int b) { return Make(Op::kDiv, a, b); }
  int Neg(int a) { return Make(Op::kNeg, a); }

  const Node& node(int id) const { return nodes_[id]; }
  int size() const { return static_cast<int>(nodes_.size()); }
  bool IsConstant(int id) const { return nodes_[id].op == Op::kConst; }
  bool IsConstant(int id, double value) const {
    return nodes_[id].op == Op::kConst && nodes_[id].c == value;
  }
  int zero() const { return zero_; }
  int one() const { return one_; }

  // Marks every node reachable from roots (including the roots); a vector of size().
  std::vector<char> Reachable(const std::vector<int>& roots) const;

  // d root / d symbol for every root (exact symbolic derivatives, as nodes of this graph).
  std::vector<int> Derivative(const std::vector<int>& roots, int symbol);

  // The same for each of symbols: Derivative(roots, s) for s in symbols, one forward sweep
  // each over the nodes reachable from roots (found once).
  std::vector<std::vector<int>> Derivatives(const std::vector<int>& roots,
                                            const std::vector<int>& symbols);

  // The same, sparse: for each of symbols, the (index into roots, node) pairs of the roots
  // whose derivative is not zero, in the order of roots. Its memory is bounded by the budget
  // (one unit per pair), however many roots and symbols there are.
  std::vector<std::vector<std::pair<int, int>>> SparseDerivatives(const std::vector<int>& roots,
                                                                  const std::vector<int>& symbols);

  // Reverse mode: d(sum_r seeds[r] * roots[r]) / d symbol for each of symbols, as nodes (one
  // backward sweep over the DAG, however many symbols). With seeds = lambda this is the
  // contracted gradient z -> f_z^T lambda whose forward derivatives are lambda . f_zz.
  std::vector<int> Gradient(const std::vector<int>& roots, const std::vector<int>& seeds,
                            const std::vector<int>& symbols);

  // The roots with every variable whose symbol s has replacement[s] >= 0 replaced by that
  // node (symbols beyond replacement.size() are kept).
  std::vector<int> Substitute(const std::vector<int>& roots, const std::vector<int>& replacement);

  // Whether any root depends on symbol.
  bool DependsOn(const std::vector<int>& roots, int symbol) const;

 private:
  struct Key {
    Op op;
    int a, b;
    std::uint64_t c;
    bool operator==(const Key& o) const { return op == o.op && a == o.a && b == o.b && c == o.c; }
  };
  struct KeyHash {
    std::size_t operator()(const Key& k) const;
  };
  int Intern(Op op, int a, int b, double c);
  int Simplify(Op op, int a, int b, double c);
  int DerivativeOf(int id, const std::vector<int>& d);
  void Spend(long units) {
    work_ += units;
    if (work_ > budget_) throw GraphTooLarge{budget_};
  }

  std::vector<Node> nodes_;
  std::unordered_map<Key, int, KeyHash> index_;
  int zero_ = -1, one_ = -1;
  long budget_, work_ = 0;
};

}  // namespace ddpd::expr
