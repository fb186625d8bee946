#pragma once
// Standard normal numbers from a 64-bit seed, identical on every platform and standard
// library (std::normal_distribution is not specified bit for bit): splitmix64 seeding,
// xoshiro256** bits, Box-Muller.

#include <cmath>
#include <cstdint>

namespace ddpd {

class NormalStream {
 public:
  // Distinct (seed, stream) pairs give independent streams: one stream per Monte Carlo sample
  // makes results independent of how samples are spread over threads.
  NormalStream(uint64_t seed, uint64_t stream) {
    uint64_t s = seed ^ (0x9E3779B97F4A7C15ull * (stream + 1));
    for (auto& word : state_) word = SplitMix(s);
  }

  double Next() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = Uniform(), u2 = Uniform();
    const double radius = std::sqrt(-2.0 * std::log(u1));
    const double angle = 6.283185307179586 * u2;
    spare_ = radius * std::sin(angle);
    has_spare_ = true;
    return radius * std::cos(angle);
  }

 private:
  static uint64_t SplitMix(uint64_t& x) {
    uint64_t z = (x += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  static uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t Bits() {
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
  // In (0, 1]: never 0, so log(u) is finite.
  double Uniform() { return (static_cast<double>(Bits() >> 11) + 1.0) * 0x1.0p-53; }

  uint64_t state_[4];
  double spare_ = 0;
  bool has_spare_ = false;
};

}  // namespace ddpd
