#include "formats/random.h"

#include <cmath>
#include <limits>

namespace bingrasp {

namespace {

uint64_t SplitMix64(uint64_t* state) {
  uint64_t z = (*state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

}  // namespace

uint64_t StableHash64(std::string_view text) {
  uint64_t h = 0xCBF29CE484222325ULL;
  for (unsigned char c : text) {
    h ^= c;
    h *= 0x100000001B3ULL;
  }
  return h;
}

RandomStream::RandomStream(uint64_t seed, int64_t scene_index, std::string_view stream_name) {
  // Each key part goes through its own SplitMix64 round so that nearby seeds, indices and
  // names give unrelated states.
  uint64_t sm = seed;
  uint64_t key = SplitMix64(&sm);
  sm = key ^ static_cast<uint64_t>(scene_index);
  key = SplitMix64(&sm);
  sm = key ^ StableHash64(stream_name);
  for (uint64_t& s : s_) s = SplitMix64(&sm);
  if ((s_[0] | s_[1] | s_[2] | s_[3]) == 0) s_[0] = 1;  // xoshiro's one forbidden state
}

uint64_t RandomStream::NextU64() {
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

double RandomStream::Uniform01() {
  return static_cast<double>(NextU64() >> 11) * (1.0 / 9007199254740992.0);
}

double RandomStream::Uniform(double lo, double hi) {
  const double x = lo + (hi - lo) * Uniform01();
  return x < hi ? x : lo;  // rounding can reach hi; keep the interval half-open
}

int64_t RandomStream::UniformInt(int64_t lo, int64_t hi) {
  if (hi <= lo) return lo;
  const uint64_t range = static_cast<uint64_t>(hi) - static_cast<uint64_t>(lo);
  if (range == std::numeric_limits<uint64_t>::max()) return static_cast<int64_t>(NextU64());
  const uint64_t n = range + 1;
  // Rejection sampling: accept only below the largest multiple of n.
  const uint64_t limit =
      std::numeric_limits<uint64_t>::max() - (std::numeric_limits<uint64_t>::max() % n);
  uint64_t x;
  do {
    x = NextU64();
  } while (x >= limit);
  return static_cast<int64_t>(static_cast<uint64_t>(lo) + x % n);
}

double RandomStream::Normal() {
  if (has_spare_normal_) {
    has_spare_normal_ = false;
    return spare_normal_;
  }
  // u1 in (0, 1] so the log is finite.
  const double u1 = 1.0 - Uniform01();
  const double u2 = Uniform01();
  has_spare_normal_ = true;
  return BoxMuller(u1, u2, &spare_normal_);
}

}  // namespace bingrasp
