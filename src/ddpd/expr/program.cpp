// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/expr/program.hpp"

#include <cmath>
#include <stdexcept>

namespace ddpd::expr {

Program::Program(const Graph& graph, const std::vector<int>& outputs, int num_symbols)
    : inputs_(num_symbols, -1) {
  const std::vector<char> reach = graph.Reachable(outputs);
  std::vector<int> reg(graph.size(), -1);
  int next = 0;
  for (int id = 0; id < graph.size(); ++id) {
    if (!reach[id]) continue;
    reg[id] = next++;
    const Node& n = graph.node(id);
    constants_.push_back(n.op == Op::kConst ? n.c : 0.0);
    if (n.op == Op::kVar) {
      if (n.a < 0 || n.a >= num_symbols) throw std::logic_error("Program: symbol out of range");
      inputs_[n.a] = reg[id];
    } else if (n.op != Op::kConst) {
      code_.push_back(Instruction{n.op, reg[id], reg[n.a], n.b >= 0 ? reg[n.b] : 0, n.c});
    }
  }
  for (int o : outputs) outputs_.push_back(reg[o]);
}

void Program::Run(double* r) const {
  for (const Instruction& in : code_) {
    const double a = r[in.a];
    double v;
    switch (in.op) {
      case Op::kAdd:
        v = a + r[in.b];
        break;
      case Op::kSub:
        v = a - r[in.b];
        break;
      case Op::kMul:
        v = a * r[in.b];
        break;
      case Op::kDiv:
        v = a / r[in.b];
        break;
      case Op::kNeg:
        v = -a;
        break;
      case Op::kPowConst:
        v = in.c == 2.0 ? a * a : std::pow(a, in.c);
        break;
      case Op::kPow:
        v = std::pow(a, r[in.b]);
        break;
      case Op::kSin:
        v = std::sin(a);
        break;
      case Op::kCos:
        v = std::cos(a);
        break;
      case Op::kTan:
        v = std::tan(a);
        break;
      case Op::kExp:
        v = std::exp(a);
        break;
      case Op::kLog:
        v = std::log(a);
        break;
      case Op::kSqrt:
        v = std::sqrt(a);
        break;
      case Op::kTanh:
        v = std::tanh(a);
        break;
      case Op::kSinh:
        v = std::sinh(a);
        break;
      case Op::kCosh:
        v = std::cosh(a);
        break;
      case Op::kAtan:
        v = std::atan(a);
        break;
      case Op::kAtan2:
        v = std::atan2(a, r[in.b]);
        break;
      case Op::kKernel:
      case Op::kClamp:
      case Op::kClampIn:
        v = Apply(in.op, a, 0.0, in.c);  // a few per delay: the call is not the cost
        break;
      default:
        v = 0;
        break;  // kConst, kVar never appear as instructions
    }
    r[in.out] = v;
  }
}

}  // namespace ddpd::expr
