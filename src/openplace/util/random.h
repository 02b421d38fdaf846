#pragma once
// A small, fully specified random generator. std::mt19937 is portable but the
// std distributions are not (their algorithms are implementation-defined), and
// the synthetic scans must be byte-identical for a seed on any toolchain, so
// the distributions are written here. Engine: xoshiro256** (Blackman & Vigna),
// seeded through splitmix64.
#include <cmath>
#include <cstdint>
#include <string_view>

namespace openplace {

inline uint64_t SplitMix64(uint64_t& state) {
  uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// 64-bit FNV-1a of a string: a hash that is the same on every toolchain
// (std::hash is not), for seeds derived from text.
inline uint64_t StableHash(std::string_view text) {
  uint64_t h = 0xCBF29CE484222325ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 0x100000001B3ull;
  }
  return h;
}

// Mixes a seed with a stream id, so that sub-tasks (a floor, a scanner
// station) get independent streams whatever order they run in.
inline uint64_t DeriveSeed(uint64_t seed, uint64_t stream) {
  uint64_t s = seed ^ (0xD1B54A32D192ED03ull * (stream + 1));
  return SplitMix64(s);
}

// One uniform draw in [0, 1) fixed by (seed, stream): the same on every
// toolchain (randomised conformal sets draw their u this way).
inline double UniformFromSeed(uint64_t seed, uint64_t stream) {
  uint64_t s = DeriveSeed(seed, stream);
  return static_cast<double>(SplitMix64(s) >> 11) * 0x1.0p-53;
}

class Rng {
 public:
  explicit Rng(uint64_t seed) {
    for (uint64_t& word : s_) word = SplitMix64(seed);
  }

  uint64_t Next() {
    const uint64_t result = Rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = Rotl(s_[3], 45);
    return result;
  }

  // Uniform in [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [0, n); n > 0. Lemire's multiply-shift (bias < 2^-64 * n).
  uint64_t Index(uint64_t n) { return static_cast<uint64_t>((static_cast<unsigned __int128>(Next()) * n) >> 64); }
  int Int(int lo, int hi_inclusive) {
    return lo + static_cast<int>(Index(static_cast<uint64_t>(hi_inclusive - lo + 1)));
  }
  bool Bernoulli(double p) { return Uniform() < p; }
  // Standard normal by the Box-Muller transform (one value per call).
  double Normal() {
    double u1 = Uniform();
    if (u1 < 1e-300) u1 = 1e-300;
    const double u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  double Normal(double mean, double sigma) { return mean + sigma * Normal(); }

 private:
  static uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
};

}  // namespace openplace
