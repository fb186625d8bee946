// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Process exit codes (docs/cli.md, "Exit codes"): scripts depend on these values.

namespace ddpd::commands {

constexpr int kExitSuccess = 0;             // a finite solution was written
constexpr int kExitInternalError = 1;       // I/O failure or a bug
constexpr int kExitInvalidInput = 2;        // bad config, option or input file
constexpr int kExitNoSolution = 3;          // no finite solution exists (nothing written)
constexpr int kExitDerivativeMismatch = 4;  // ddpd check: analytic and numeric derivatives disagree
constexpr int kExitNotConverged = 5;        // the result was written but the solve did not converge

}  // namespace ddpd::commands
