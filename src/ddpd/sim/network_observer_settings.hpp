// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// How the network observer (sim/network_observer.hpp) corrects its estimate of a network's
// state from the plant's measurements: the config's `observer:` and `kalman:` keys.

namespace ddpd {

// Variances per step, in the model's own units. q_h = q_v = 1e-2, r = 1e-6, p0 = 1e-4: see
// docs/simulation-and-mpc.md, "The network observer", for how these were chosen.
struct KalmanNoise {
  double hidden_process = 1e-2;   // q_h
  double visible_process = 1e-2;  // q_v
  double measurement = 1e-6;      // r (> 0: keeps H P⁻ Hᵀ + r I positive definite)
  double initial = 1e-4;          // p0: P_0 = p0 I
};

enum class ObserverCorrection {
  kReplace,  // the visible units are replaced by the measurement (`observer: network`)
  kKalman,   // an extended Kalman filter on the window (`observer: kalman`)
};

struct NetworkObserverSettings {
  ObserverCorrection correction = ObserverCorrection::kReplace;
  KalmanNoise noise;  // kKalman only
};

}  // namespace ddpd
