// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Portable seeded random bits: xoshiro256** seeded through splitmix64 from (seed, stream,
// salt). The same seed gives the same numbers on every platform and standard library; distinct
// streams (one per Monte Carlo sample, per training trajectory, ...) are independent, and the
// salt keeps the streams of different uses apart.

#include <cstdint>

namespace ddpd {

class RandomBits {
 public:
  RandomBits(uint64_t seed, uint64_t stream, uint64_t salt) {
    uint64_t s = seed ^ (salt * (stream + 1));
    for (auto& word : state_) word = SplitMix(s);
  }

  uint64_t Next() {
    const uint64_t result = Rotl(state_[1] * 5, 7) * 9;
    const uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = Rotl(state_[3], 45);
    return result;
  }
  // The top 53 bits as a double in [0, 1).
  double UniformClosedOpen() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  // In (0, 1]: never 0, so log(u) is finite.
  double UniformOpenClosed() { return (static_cast<double>(Next() >> 11) + 1.0) * 0x1.0p-53; }

 private:
  static uint64_t SplitMix(uint64_t& x) {
    uint64_t z = (x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  static uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

  uint64_t state_[4];
};

}  // namespace ddpd
