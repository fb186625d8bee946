// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A flat, compiled evaluation program for some nodes of a Graph: one register per node that the
// outputs need (constants preloaded once, variables loaded by the caller), and one instruction
// per operation node in topological order. Evaluating is a single loop over a contiguous
// instruction array writing into a caller-owned register array: no tree walk, no allocation.
// Hash-consing already merged common subexpressions, so each is one instruction.

#include <cstdint>
#include <vector>

#include "ddpd/expr/graph.hpp"

namespace ddpd::expr {

class Program {
 public:
  Program() = default;
  // Compiles the nodes reachable from outputs. num_symbols: variables have symbols < this.
  Program(const Graph& graph, const std::vector<int>& outputs, int num_symbols);

  // A register array with the constants in place (size num_registers()); make one per thread.
  std::vector<double> NewRegisters() const { return constants_; }
  int num_registers() const { return static_cast<int>(constants_.size()); }
  int num_instructions() const { return static_cast<int>(code_.size()); }

  // Register of the variable with this symbol, or -1 if no output depends on it.
  int input_register(int symbol) const { return inputs_[symbol]; }
  int output_register(int output) const { return outputs_[output]; }
  int num_outputs() const { return static_cast<int>(outputs_.size()); }

  // Runs the instructions over regs (inputs already stored at their registers).
  void Run(double* regs) const;

 private:
  struct Instruction {
    Op op;
    int out, a, b;
    double c;
  };
  std::vector<Instruction> code_;
  std::vector<double> constants_;
  std::vector<int> inputs_;
  std::vector<int> outputs_;
};

}  // namespace ddpd::expr
