// The one random module. There is no global generator: every random choice draws from a
// stream keyed by (dataset seed, scene index, stream name), so a scene is the same on any
// machine, shard or thread. The algorithms (xoshiro256**, SplitMix64 seeding, our own
// uniform/normal transforms) are fixed here, so results do not depend on the C++ library;
// random_test.cpp pins the sequences (known answers), so a change to seeding cannot go
// unnoticed.
// - RandomStream: a keyed stream for scene-level choices (poses, appearance, counts).
// - PixelRng: the fast inline generator for per-pixel draws, seeded from a RandomStream
//   (one per band of rows: the band's draws are a fixed sequence whichever thread runs it).
// - HashKey / MixBits: stateless keyed hashes where a draw must be a function of its
//   coordinates (a light sample per pixel, value noise lattices).
#pragma once

#include <cmath>
#include <cstdint>
#include <string_view>

namespace bingrasp {

// Box-Muller: two standard normals from u1 in (0, 1] and u2 in [0, 1); returns the cosine
// one and leaves the sine one in *spare (each generator hands the spare out next).
inline double BoxMuller(double u1, double u2, double* spare) {
  const double r = std::sqrt(-2.0 * std::log(u1)), a = 6.283185307179586 * u2;
  *spare = r * std::sin(a);
  return r * std::cos(a);
}

class RandomStream {
 public:
  RandomStream(uint64_t seed, int64_t scene_index, std::string_view stream_name);

  uint64_t NextU64();
  // Uniform in [0, 1) with 53 random bits.
  double Uniform01();
  // Uniform in [lo, hi).
  double Uniform(double lo, double hi);
  // Uniform integer in [lo, hi] (inclusive), unbiased.
  int64_t UniformInt(int64_t lo, int64_t hi);
  // Standard normal (Box-Muller, deterministic pairing).
  double Normal();
  double Normal(double mean, double sigma) { return mean + sigma * Normal(); }
  bool Bernoulli(double p) { return Uniform01() < p; }

 private:
  uint64_t s_[4];
  bool has_spare_normal_ = false;
  double spare_normal_ = 0.0;
};

// SplitMix64 finaliser: a fixed, platform-independent mix of a 64-bit key.
inline uint64_t MixBits(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

inline uint64_t HashKey(uint64_t key, int64_t a, int64_t b = 0, int64_t c = 0) {
  uint64_t h = MixBits(key ^ MixBits(static_cast<uint64_t>(a)));
  h = MixBits(h ^ static_cast<uint64_t>(b));
  return MixBits(h ^ static_cast<uint64_t>(c));
}

inline float HashToUnit(uint64_t h) { return static_cast<float>(h >> 40) * (1.0f / 16777216.0f); }

// A fast inline generator for per-pixel draws (SplitMix64 steps), seeded from a band's
// RandomStream: the band's draws are then a fixed sequence whichever thread runs it.
class PixelRng {
 public:
  explicit PixelRng(uint64_t seed) : state_(seed) {}
  uint64_t NextU64() { return MixBits(state_ += 0x9E3779B97F4A7C15ull); }
  double Uniform01() { return static_cast<double>(NextU64() >> 11) * 0x1.0p-53; }
  // Standard normal (Box-Muller, both values used in turn).
  double Normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = (static_cast<double>(NextU64() >> 11) + 1.0) * 0x1.0p-53;  // (0, 1]
    const double u2 = Uniform01();
    has_spare_ = true;
    return BoxMuller(u1, u2, &spare_);
  }
  // Near-Gaussian, unit variance: sum of four 16-bit uniforms (cheap, for image noise).
  float QuickNormal() {
    const uint64_t r = NextU64();
    const float s =
        static_cast<float>((r & 0xFFFF) + ((r >> 16) & 0xFFFF) + ((r >> 32) & 0xFFFF) + (r >> 48)) *
            (1.0f / 65535.0f) -
        2.0f;
    return s * 1.7320508f;
  }

 private:
  uint64_t state_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

// 64-bit FNV-1a of a string (stable across platforms).
uint64_t StableHash64(std::string_view text);

}  // namespace bingrasp
