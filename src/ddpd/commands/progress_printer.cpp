// SPDX-License-Identifier: BSD-3-Clause
#include "ddpd/commands/progress_printer.hpp"

namespace ddpd::commands {

void ProgressPrinter::Header() const {
  std::fprintf(out_, "%5s %22s %11s %11s %8s %9s %10s %9s\n", "iter", "cost", "expected", "actual",
               "alpha", "mu", "step", "time[s]");
}

void ProgressPrinter::Row(const IterationRecord& r) const {
  if (r.iteration == 0) {
    std::fprintf(out_, "%5d %22.15g %11s %11s %8s %9s %10s %9.4f\n", 0, r.cost, "", "", "", "", "",
                 r.time_s);
  } else if (r.accepted) {
    std::fprintf(out_, "%5d %22.15g %11.3e %11.3e %8.4f %9.2e %10.3e %9.4f\n", r.iteration, r.cost,
                 r.expected_reduction, r.actual_reduction, r.alpha, r.mu, r.step_norm, r.time_s);
  } else {
    std::fprintf(out_, "%5d %22.15g %11.3e %11s %8s %9.2e %10.3e %9.4f  (no step)\n", r.iteration,
                 r.cost, r.expected_reduction, "-", "-", r.mu, r.step_norm, r.time_s);
  }
  std::fflush(out_);
}

}  // namespace ddpd::commands
