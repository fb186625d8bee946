// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Standard normal numbers from a 64-bit seed, identical on every platform and standard
// library (std::normal_distribution is not specified bit for bit): RandomBits, Box-Muller.

#include <cmath>
#include <cstdint>

#include "ddpd/core/random_bits.hpp"

namespace ddpd {

class NormalStream {
 public:
  // Distinct (seed, stream) pairs give independent streams: one stream per Monte Carlo sample
  // makes results independent of how samples are spread over threads.
  NormalStream(uint64_t seed, uint64_t stream) : bits_(seed, stream, 0x9E3779B97F4A7C15ull) {}

  double Next() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = bits_.UniformOpenClosed(), u2 = bits_.UniformOpenClosed();
    const double radius = std::sqrt(-2.0 * std::log(u1));
    const double angle = 6.283185307179586 * u2;
    spare_ = radius * std::sin(angle);
    has_spare_ = true;
    return radius * std::cos(angle);
  }

 private:
  RandomBits bits_;
  double spare_ = 0;
  bool has_spare_ = false;
};

}  // namespace ddpd
