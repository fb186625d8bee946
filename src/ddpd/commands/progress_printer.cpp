// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/commands/progress_printer.hpp"

namespace ddpd::commands {

void ProgressPrinter::Header() const {
  std::fprintf(out_, "%5s %22s %11s %11s %8s %9s %10s %9s", "iter", "cost", "expected", "actual",
               "alpha", "mu", "step", "time[s]");
  if (constrained_) std::fprintf(out_, " %5s %10s %9s", "outer", "violation", "rho");
  std::fputc('\n', out_);
}

void ProgressPrinter::Row(const IterationRecord& r) const {
  if (r.iteration == 0) {
    std::fprintf(out_, "%5d %22.15g %11s %11s %8s %9s %10s %9.4f", 0, r.cost, "", "", "", "", "",
                 r.time_s);
  } else if (r.accepted) {
    std::fprintf(out_, "%5d %22.15g %11.3e %11.3e %8.4f %9.2e %10.3e %9.4f", r.iteration, r.cost,
                 r.expected_reduction, r.actual_reduction, r.alpha, r.mu, r.step_norm, r.time_s);
  } else {
    std::fprintf(out_, "%5d %22.15g %11.3e %11s %8s %9.2e %10.3e %9.4f", r.iteration, r.cost,
                 r.expected_reduction, "-", "-", r.mu, r.step_norm, r.time_s);
  }
  if (constrained_)
    std::fprintf(out_, " %5d %10.3e %9.2e", r.outer_iteration, r.constraint_violation, r.penalty);
  std::fputs(r.iteration != 0 && !r.accepted ? "  (no step)\n" : "\n", out_);
  std::fflush(out_);
}

}  // namespace ddpd::commands
