// Explicit, seeded random streams. There is no global generator: every consumer owns a
// stream derived from the run seed and a stream id (environment index, agent, role ...).
#pragma once

#include <cmath>
#include <cstdint>

namespace cimarl {

// SplitMix64 step: used to expand seeds and to hash (seed, stream) pairs.
inline uint64_t splitmix64(uint64_t& x) {
  uint64_t z = (x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// xoshiro256** generator with helpers for the distributions the project uses.
class Rng {
 public:
  explicit Rng(uint64_t seed = 0) { reseed(seed); }

  // The stream `stream` of run seed `seed`; distinct pairs give independent-looking streams.
  static Rng derive(uint64_t seed, uint64_t stream) {
    uint64_t x = seed;
    uint64_t a = splitmix64(x);
    uint64_t y = stream ^ 0xD1B54A32D192ED03ull;
    uint64_t b = splitmix64(y);
    return Rng(a ^ (b * 0x9E3779B97F4A7C15ull));
  }

  void reseed(uint64_t seed) {
    uint64_t x = seed;
    for (auto& w : s_) w = splitmix64(x);
  }

  uint64_t next_u64() {
    const uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform in (0, 1): never 0, safe for logarithms.
  double uniform_open() { return (static_cast<double>(next_u64() >> 11) + 0.5) * 0x1.0p-53; }
  float uniform_float() { return static_cast<float>(next_u64() >> 40) * 0x1.0p-24f; }
  // Uniform float in the open interval (0, 1): k + 1/2 over 2^23, from 2^-24 to 1 - 2^-24.
  float uniform_open_float() { return (static_cast<float>(next_u64() >> 41) + 0.5f) * 0x1.0p-23f; }
  // Uniform integer in [0, n).
  uint64_t below(uint64_t n) {
    // Lemire's multiply-shift; the bias is below 2^-64 * n, irrelevant for replay sampling.
    return static_cast<uint64_t>((static_cast<unsigned __int128>(next_u64()) * n) >> 64);
  }
  // Standard normal (Box-Muller, one value per call for a state free of caches).
  double normal() {
    const double u1 = uniform_open();
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

  // The full state, for checkpoints.
  void get_state(uint64_t out[4]) const {
    for (int i = 0; i < 4; ++i) out[i] = s_[i];
  }
  void set_state(const uint64_t in[4]) {
    for (int i = 0; i < 4; ++i) s_[i] = in[i];
  }

 private:
  static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
};

}  // namespace cimarl
