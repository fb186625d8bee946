// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/expr/graph.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <utility>

namespace ddpd::expr {
namespace {

bool IsUnary(Op op) {
  switch (op) {
    case Op::kNeg:
    case Op::kPowConst:
    case Op::kSin:
    case Op::kCos:
    case Op::kTan:
    case Op::kExp:
    case Op::kLog:
    case Op::kSqrt:
    case Op::kTanh:
    case Op::kSinh:
    case Op::kCosh:
    case Op::kAtan:
    case Op::kKernel:
    case Op::kClamp:
    case Op::kClampIn:
      return true;
    default:
      return false;
  }
}

bool UsesConstant(Op op) {
  return op == Op::kPowConst || op == Op::kKernel || op == Op::kClamp || op == Op::kClampIn;
}

// The kernels on half-open intervals [a, b) of x: where a piece of the kernel ends (the linear
// kernel's kinks, the cubic's jumps of the second derivative), the derivatives are those of the
// piece to the right, i.e. the derivative in s from above, the same rule for every slot, so
// that the slot weights' derivatives still sum to the derivative of the interpolated value.
double LinearKernel(double x, int order) {
  if (x != x) return x;  // a NaN delay stays NaN (a rejected step), never a silent 0
  if (x >= -1 && x < 0) return order == 0 ? 1 + x : 1;
  if (x >= 0 && x < 1) return order == 0 ? 1 - x : -1;
  return 0;
}

// Catmull-Rom (Keys, a = -1/2): 3/2 r^3 - 5/2 r^2 + 1 for r = |x| < 1,
// -1/2 r^3 + 5/2 r^2 - 4 r + 2 for 1 <= r < 2; derivatives in x up to the third.
double CubicKernel(double x, int order) {
  if (x != x) return x;
  const double r = std::abs(x), sign = x < 0 ? -1.0 : 1.0;
  const bool inner = x >= -1 && x < 1, outer = (x >= -2 && x < -1) || (x >= 1 && x < 2);
  if (!inner && !outer) return 0;
  switch (order) {
    case 0:
      return inner ? (1.5 * r - 2.5) * r * r + 1 : ((-0.5 * r + 2.5) * r - 4) * r + 2;
    case 1:
      return sign * (inner ? (4.5 * r - 5) * r : (-1.5 * r + 5) * r - 4);
    case 2:
      return inner ? 9 * r - 5 : -3 * r + 5;
    default:
      return sign * (inner ? 9 : -3);
  }
}

double Kernel(double x, double code) {
  const int c = static_cast<int>(code);
  return c / 4 == 0 ? LinearKernel(x, c % 4) : CubicKernel(x, c % 4);
}

// Whether a kernel node's derivative is zero almost everywhere (piecewise constant).
bool KernelDerivativeVanishes(double code) {
  const int c = static_cast<int>(code);
  return c % 4 >= (c / 4 == 0 ? 1 : 3);
}

std::uint64_t Bits(double value) {
  std::uint64_t bits;
  std::memcpy(&bits, &value, sizeof bits);
  return bits;
}

}  // namespace

double Apply(Op op, double a, double b, double c) {
  switch (op) {
    case Op::kConst:
      return c;
    case Op::kVar:
      return a;
    case Op::kAdd:
      return a + b;
    case Op::kSub:
      return a - b;
    case Op::kMul:
      return a * b;
    case Op::kDiv:
      return a / b;
    case Op::kNeg:
      return -a;
    case Op::kPowConst:
      return c == 2.0 ? a * a : std::pow(a, c);
    case Op::kPow:
      return std::pow(a, b);
    case Op::kSin:
      return std::sin(a);
    case Op::kCos:
      return std::cos(a);
    case Op::kTan:
      return std::tan(a);
    case Op::kExp:
      return std::exp(a);
    case Op::kLog:
      return std::log(a);
    case Op::kSqrt:
      return std::sqrt(a);
    case Op::kTanh:
      return std::tanh(a);
    case Op::kSinh:
      return std::sinh(a);
    case Op::kCosh:
      return std::cosh(a);
    case Op::kAtan:
      return std::atan(a);
    case Op::kAtan2:
      return std::atan2(a, b);
    case Op::kKernel:
      return Kernel(a, c);
    case Op::kClamp:
      return a != a ? a : std::min(std::max(a, 0.0), c);
    case Op::kClampIn:
      return a >= 0 && a < c ? 1.0 : 0.0;  // from above at both ends, as the kernels
  }
  return 0;
}

std::size_t Graph::KeyHash::operator()(const Key& k) const {
  std::uint64_t h = static_cast<std::uint64_t>(k.op) * 0x9E3779B97F4A7C15ull;
  h ^= static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.a)) + 0x9E3779B97F4A7C15ull +
       (h << 6) + (h >> 2);
  h ^= static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.b)) + 0x9E3779B97F4A7C15ull +
       (h << 6) + (h >> 2);
  h ^= k.c + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
  return static_cast<size_t>(h);
}

Graph::Graph(long budget) : budget_(budget) {
  zero_ = Constant(0.0);
  one_ = Constant(1.0);
}

int Graph::Intern(Op op, int a, int b, double c) {
  const Key key{op, a, b, Bits(c)};
  const auto it = index_.find(key);
  if (it != index_.end()) return it->second;
  Spend(10);  // a new node: a hash insertion and memory, ~10x a lookup
  const int id = size();
  nodes_.push_back(Node{op, a, b, c});
  index_.emplace(key, id);
  return id;
}

int Graph::Constant(double value) {
  if (value == 0.0) value = 0.0;  // one zero: -0 and +0 fold to the same node
  return Intern(Op::kConst, -1, -1, value);
}

int Graph::Variable(int symbol) { return Intern(Op::kVar, symbol, -1, 0.0); }

int Graph::Make(Op op, int a, int b, double c) {
  if (IsUnary(op)) b = -1;
  if (!UsesConstant(op)) c = 0;
  return Simplify(op, a, b, c);
}

int Graph::Simplify(Op op, int a, int b, double c) {
  Spend(1);
  const bool ca = IsConstant(a), cb = b >= 0 && IsConstant(b);
  if (ca && (b < 0 || cb)) return Constant(Apply(op, nodes_[a].c, cb ? nodes_[b].c : 0.0, c));
  switch (op) {
    case Op::kAdd:
      if (IsConstant(a, 0)) return b;
      if (IsConstant(b, 0)) return a;
      if (nodes_[b].op == Op::kNeg) return Simplify(Op::kSub, a, nodes_[b].a, 0);
      if (a > b) std::swap(a, b);  // commutative: one node for a + b and b + a
      break;
    case Op::kSub:
      if (IsConstant(b, 0)) return a;
      if (IsConstant(a, 0)) return Simplify(Op::kNeg, b, -1, 0);
      if (a == b) return zero_;
      if (nodes_[b].op == Op::kNeg) return Simplify(Op::kAdd, a, nodes_[b].a, 0);
      break;
    case Op::kMul:
      if (IsConstant(a, 0) || IsConstant(b, 0)) return zero_;
      if (IsConstant(a, 1)) return b;
      if (IsConstant(b, 1)) return a;
      if (IsConstant(a, -1)) return Simplify(Op::kNeg, b, -1, 0);
      if (IsConstant(b, -1)) return Simplify(Op::kNeg, a, -1, 0);
      if (a > b) std::swap(a, b);
      break;
    case Op::kDiv:
      if (IsConstant(a, 0)) return zero_;
      if (IsConstant(b, 1)) return a;
      if (IsConstant(b, -1)) return Simplify(Op::kNeg, a, -1, 0);
      break;
    case Op::kNeg:
      if (nodes_[a].op == Op::kNeg) return nodes_[a].a;
      break;
    case Op::kPowConst:
      if (c == 1.0) return a;
      if (c == 0.0) return one_;  // as std::pow: x^0 = 1 for every x
      break;
    case Op::kPow:
      if (cb) return Simplify(Op::kPowConst, a, -1, nodes_[b].c);
      break;
    default:
      break;
  }
  return Intern(op, a, b, c);
}

std::vector<char> Graph::Reachable(const std::vector<int>& roots) const {
  std::vector<char> reach(nodes_.size(), 0);  // O(size): callers Spend for it
  for (int r : roots) reach[r] = 1;
  for (int id = size() - 1; id >= 0; --id) {
    if (!reach[id]) continue;
    const Node& n = nodes_[id];
    if (n.op == Op::kConst || n.op == Op::kVar) continue;
    reach[n.a] = 1;
    if (n.b >= 0) reach[n.b] = 1;
  }
  return reach;
}

bool Graph::DependsOn(const std::vector<int>& roots, int symbol) const {
  const std::vector<char> reach = Reachable(roots);
  for (int id = 0; id < size(); ++id)
    if (reach[id] && nodes_[id].op == Op::kVar && nodes_[id].a == symbol) return true;
  return false;
}

// d(id) from the derivatives d of its operands (chain rule of one operation).
int Graph::DerivativeOf(int id, const std::vector<int>& d) {
  const Node n = nodes_[id];  // a copy: making nodes may reallocate nodes_
  const int a = n.a, b = n.b;
  const int da = (n.op == Op::kConst || n.op == Op::kVar) ? zero_ : d[a];
  const int db = b >= 0 ? d[b] : zero_;
  const bool za = da == zero_, zb = db == zero_;
  if (za && zb) return zero_;
  switch (n.op) {
    case Op::kConst:
    case Op::kVar:
      return zero_;  // handled by the caller
    case Op::kAdd:
      return Add(da, db);
    case Op::kSub:
      return Sub(da, db);
    case Op::kMul:
      return Add(Mul(da, b), Mul(a, db));
    case Op::kDiv:  // (da - (a/b) db) / b
      return Div(Sub(da, Mul(id, db)), b);
    case Op::kNeg:
      return Neg(da);
    case Op::kPowConst:
      return Mul(Mul(Constant(n.c), Make(Op::kPowConst, a, -1, n.c - 1.0)), da);
    case Op::kPow:  // x^y (y' log x + y x'/x)
      return Mul(id, Add(Mul(db, Make(Op::kLog, a)), Div(Mul(b, da), a)));
    case Op::kSin:
      return Mul(Make(Op::kCos, a), da);
    case Op::kCos:
      return Neg(Mul(Make(Op::kSin, a), da));
    case Op::kTan:
      return Mul(Add(one_, Mul(id, id)), da);
    case Op::kExp:
      return Mul(id, da);
    case Op::kLog:
      return Div(da, a);
    case Op::kSqrt:
      return Div(da, Mul(Constant(2.0), id));
    case Op::kTanh:
      return Mul(Sub(one_, Mul(id, id)), da);
    case Op::kSinh:
      return Mul(Make(Op::kCosh, a), da);
    case Op::kCosh:
      return Mul(Make(Op::kSinh, a), da);
    case Op::kAtan:
      return Div(da, Add(one_, Mul(a, a)));
    case Op::kAtan2:  // atan2(y, x)' = (x y' - y x') / (x^2 + y^2)
      return Div(Sub(Mul(b, da), Mul(a, db)), Add(Mul(a, a), Mul(b, b)));
    case Op::kKernel:
      if (KernelDerivativeVanishes(n.c)) return zero_;
      return Mul(Make(Op::kKernel, a, -1, n.c + 1), da);
    case Op::kClamp:
      return Mul(Make(Op::kClampIn, a, -1, n.c), da);
    case Op::kClampIn:
      return zero_;
  }
  return zero_;
}

std::vector<int> Graph::Derivative(const std::vector<int>& roots, int symbol) {
  return Derivatives(roots, {symbol})[0];
}

std::vector<std::vector<int>> Graph::Derivatives(const std::vector<int>& roots,
                                                 const std::vector<int>& symbols) {
  Spend(static_cast<long>(roots.size() * symbols.size()));  // the dense columns
  const std::vector<std::vector<std::pair<int, int>>> sparse = SparseDerivatives(roots, symbols);
  std::vector<std::vector<int>> out(symbols.size(), std::vector<int>(roots.size(), zero_));
  for (size_t s = 0; s < sparse.size(); ++s)
    for (const auto& [root, node] : sparse[s]) out[s][root] = node;
  return out;
}

std::vector<std::vector<std::pair<int, int>>> Graph::SparseDerivatives(
    const std::vector<int>& roots, const std::vector<int>& symbols) {
  Spend(size());
  const std::vector<char> reach = Reachable(roots);
  std::vector<int> order;  // the reachable nodes, ascending (topological)
  for (int id = 0; id < static_cast<int>(reach.size()); ++id)
    if (reach[id]) order.push_back(id);
  std::vector<int> d(reach.size(), -1);
  std::vector<std::vector<std::pair<int, int>>> out;
  out.reserve(symbols.size());
  for (int symbol : symbols) {
    Spend(static_cast<long>(order.size()));
    for (int id : order) {
      const Node& n = nodes_[id];
      if (n.op == Op::kConst)
        d[id] = zero_;
      else if (n.op == Op::kVar)
        d[id] = n.a == symbol ? one_ : zero_;
      else
        d[id] = DerivativeOf(id, d);
    }
    std::vector<std::pair<int, int>> column;
    for (size_t r = 0; r < roots.size(); ++r)
      if (d[roots[r]] != zero_) column.emplace_back(static_cast<int>(r), d[roots[r]]);
    Spend(static_cast<long>(column.size()));  // bounds the memory of the columns too
    out.push_back(std::move(column));
  }
  return out;
}

std::vector<int> Graph::Gradient(const std::vector<int>& roots, const std::vector<int>& seeds,
                                 const std::vector<int>& symbols) {
  Spend(2L * size());
  const std::vector<char> reach = Reachable(roots);
  const int count = size();
  std::vector<int> adjoint(count, zero_);
  for (size_t r = 0; r < roots.size(); ++r) adjoint[roots[r]] = Add(adjoint[roots[r]], seeds[r]);
  const auto add = [&](int child, int contribution) {
    adjoint[child] = Add(adjoint[child], contribution);
  };
  for (int id = count - 1; id >= 0; --id) {
    const int bar = adjoint[id];
    if (!reach[id] || bar == zero_) continue;
    const Node n = nodes_[id];  // a copy: making nodes may reallocate nodes_
    const int a = n.a, b = n.b;
    switch (n.op) {
      case Op::kConst:
      case Op::kVar:
        break;
      case Op::kAdd:
        add(a, bar);
        add(b, bar);
        break;
      case Op::kSub:
        add(a, bar);
        add(b, Neg(bar));
        break;
      case Op::kMul:
        add(a, Mul(bar, b));
        add(b, Mul(bar, a));
        break;
      case Op::kDiv: {  // d/da = 1/b, d/db = -(a/b)/b
        const int q = Div(bar, b);
        add(a, q);
        add(b, Neg(Mul(q, id)));
        break;
      }
      case Op::kNeg:
        add(a, Neg(bar));
        break;
      case Op::kPowConst:
        add(a, Mul(bar, Mul(Constant(n.c), Make(Op::kPowConst, a, -1, n.c - 1.0))));
        break;
      case Op::kPow: {  // d/da = b x^y / a, d/db = x^y log a
        const int scaled = Mul(bar, id);
        add(a, Div(Mul(scaled, b), a));
        add(b, Mul(scaled, Make(Op::kLog, a)));
        break;
      }
      case Op::kSin:
        add(a, Mul(bar, Make(Op::kCos, a)));
        break;
      case Op::kCos:
        add(a, Neg(Mul(bar, Make(Op::kSin, a))));
        break;
      case Op::kTan:
        add(a, Mul(bar, Add(one_, Mul(id, id))));
        break;
      case Op::kExp:
        add(a, Mul(bar, id));
        break;
      case Op::kLog:
        add(a, Div(bar, a));
        break;
      case Op::kSqrt:
        add(a, Div(bar, Mul(Constant(2.0), id)));
        break;
      case Op::kTanh:
        add(a, Mul(bar, Sub(one_, Mul(id, id))));
        break;
      case Op::kSinh:
        add(a, Mul(bar, Make(Op::kCosh, a)));
        break;
      case Op::kCosh:
        add(a, Mul(bar, Make(Op::kSinh, a)));
        break;
      case Op::kAtan:
        add(a, Div(bar, Add(one_, Mul(a, a))));
        break;
      case Op::kAtan2: {  // atan2(y, x): d/dy = x / r2, d/dx = -y / r2
        const int q = Div(bar, Add(Mul(a, a), Mul(b, b)));
        add(a, Mul(q, b));
        add(b, Neg(Mul(q, a)));
        break;
      }
      case Op::kKernel:
        if (!KernelDerivativeVanishes(n.c)) add(a, Mul(bar, Make(Op::kKernel, a, -1, n.c + 1)));
        break;
      case Op::kClamp:
        add(a, Mul(bar, Make(Op::kClampIn, a, -1, n.c)));
        break;
      case Op::kClampIn:
        break;
    }
  }
  std::unordered_map<int, int> variable;  // symbol -> its node, for the reachable variables
  for (int id = 0; id < count; ++id)
    if (reach[id] && nodes_[id].op == Op::kVar) variable.emplace(nodes_[id].a, id);
  std::vector<int> out;
  out.reserve(symbols.size());
  for (int symbol : symbols) {
    const auto it = variable.find(symbol);
    out.push_back(it == variable.end() ? zero_ : adjoint[it->second]);
  }
  return out;
}

std::vector<int> Graph::Substitute(const std::vector<int>& roots,
                                   const std::vector<int>& replacement) {
  Spend(2L * size());
  const std::vector<char> reach = Reachable(roots);
  const int count = size();
  std::vector<int> s(count, -1);
  for (int id = 0; id < count; ++id) {
    if (!reach[id]) continue;
    const Node n = nodes_[id];
    if (n.op == Op::kConst) {
      s[id] = id;
    } else if (n.op == Op::kVar) {
      const bool replaced = n.a < static_cast<int>(replacement.size()) && replacement[n.a] >= 0;
      s[id] = replaced ? replacement[n.a] : id;
    } else {
      s[id] = Make(n.op, s[n.a], n.b >= 0 ? s[n.b] : -1, n.c);
    }
  }
  std::vector<int> out;
  out.reserve(roots.size());
  for (int r : roots) out.push_back(s[r]);
  return out;
}

}  // namespace ddpd::expr
