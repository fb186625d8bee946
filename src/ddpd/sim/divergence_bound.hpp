// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The default bound on |x|_inf past which a simulated or MPC sample counts as diverged:
// one value for the library's options and for the config keys simulation.divergence_bound
// and mpc.divergence_bound that users see.

namespace ddpd {

inline constexpr double kDefaultDivergenceBound = 1e6;

}  // namespace ddpd
