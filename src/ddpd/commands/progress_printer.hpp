// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Per-iteration progress table on stderr.

#include <cstdio>

#include "ddpd/solver/summary.hpp"

namespace ddpd::commands {

class ProgressPrinter {
 public:
  explicit ProgressPrinter(std::FILE* out) : out_(out) {}
  void Header() const;
  void Row(const IterationRecord& record) const;

 private:
  std::FILE* out_;
};

}  // namespace ddpd::commands
