// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Per-iteration progress table on stderr; with constraints, also the outer iteration, the largest
// violation of a hard constraint and the largest penalty rho of each inner iteration.

#include <cstdio>

#include "ddpd/solver/summary.hpp"

namespace ddpd::commands {

class ProgressPrinter {
 public:
  explicit ProgressPrinter(std::FILE* out, bool constrained = false)
      : out_(out), constrained_(constrained) {}
  void Header() const;
  void Row(const IterationRecord& record) const;

 private:
  std::FILE* out_;
  bool constrained_;
};

}  // namespace ddpd::commands
