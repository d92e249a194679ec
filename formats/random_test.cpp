#include "formats/random.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <vector>

namespace bingrasp {
namespace {

TEST(RandomStream, SameKeySameSequence) {
  RandomStream a(42, 7, "object poses"), b(42, 7, "object poses");
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(a.NextU64(), b.NextU64()) << "draw " << i;
  RandomStream c(42, 7, "object poses"), d(42, 7, "object poses");
  for (int i = 0; i < 1000; ++i) {
    ASSERT_EQ(c.Normal(), d.Normal());
    ASSERT_EQ(c.UniformInt(-3, 11), d.UniformInt(-3, 11));
  }
}

TEST(RandomStream, DifferentKeysDifferentSequences) {
  std::set<uint64_t> firsts;
  const char* names[] = {"a", "b", "camera", "cameras", "noise", ""};
  for (uint64_t seed : {0ull, 1ull, 2ull, 0xFFFFFFFFFFFFFFFFull}) {
    for (int64_t scene : {0, 1, 2, -1, 1000000}) {
      for (const char* name : names) {
        RandomStream r(seed, scene, name);
        firsts.insert(r.NextU64());
      }
    }
  }
  EXPECT_EQ(firsts.size(), 4u * 5u * 6u);  // no two keys share a first value
}

// Pearson correlation of two streams' uniforms: independent streams give ~N(0, 1/n).
double Correlation(RandomStream a, RandomStream b, int n) {
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  for (int i = 0; i < n; ++i) {
    const double x = a.Uniform01(), y = b.Uniform01();
    sa += x;
    sb += y;
    saa += x * x;
    sbb += y * y;
    sab += x * y;
  }
  const double cov = sab / n - (sa / n) * (sb / n);
  return cov / std::sqrt((saa / n - (sa / n) * (sa / n)) * (sbb / n - (sb / n) * (sb / n)));
}

TEST(RandomStream, NeighbouringKeysAreUncorrelated) {
  const int n = 100000;
  const double five_sigma = 5.0 / std::sqrt(n);
  EXPECT_LT(std::abs(Correlation({1, 0, "x"}, {2, 0, "x"}, n)), five_sigma);
  EXPECT_LT(std::abs(Correlation({1, 0, "x"}, {1, 1, "x"}, n)), five_sigma);
  EXPECT_LT(std::abs(Correlation({1, 0, "x"}, {1, 0, "y"}, n)), five_sigma);
  // Lag-1 autocorrelation within one stream.
  RandomStream r(3, 3, "lag");
  double prev = r.Uniform01(), s = 0, s2 = 0, sp = 0;
  for (int i = 0; i < n; ++i) {
    const double x = r.Uniform01();
    s += x;
    s2 += x * x;
    sp += x * prev;
    prev = x;
  }
  const double mean = s / n, var = s2 / n - mean * mean;
  EXPECT_LT(std::abs((sp / n - mean * mean) / var), five_sigma);
}

TEST(RandomStream, UniformIsUniform) {
  RandomStream r(123, 0, "uniform");
  const int n = 200000, bins = 20;
  std::vector<int> count(bins, 0);
  double sum = 0, sum2 = 0;
  for (int i = 0; i < n; ++i) {
    const double u = r.Uniform01();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sum2 += u * u;
    ++count[static_cast<int>(u * bins)];
  }
  const double mean = sum / n;
  EXPECT_NEAR(mean, 0.5, 5 * std::sqrt(1.0 / 12 / n));
  EXPECT_NEAR(sum2 / n - mean * mean, 1.0 / 12, 0.002);
  double chi2 = 0;
  const double expected = static_cast<double>(n) / bins;
  for (int c : count) chi2 += (c - expected) * (c - expected) / expected;
  EXPECT_LT(chi2, 43.8);  // chi-square, 19 degrees of freedom, p = 0.001
  for (int i = 0; i < 1000; ++i) {
    const double x = r.Uniform(-2.0, 3.0);
    ASSERT_GE(x, -2.0);
    ASSERT_LT(x, 3.0);
  }
}

TEST(RandomStream, UniformIntIsUnbiasedAndInclusive) {
  RandomStream r(5, 9, "ints");
  const int n = 120000;
  std::vector<int> count(6, 0);
  for (int i = 0; i < n; ++i) {
    const int64_t k = r.UniformInt(10, 15);
    ASSERT_GE(k, 10);
    ASSERT_LE(k, 15);
    ++count[k - 10];
  }
  double chi2 = 0;
  for (int c : count) chi2 += (c - n / 6.0) * (c - n / 6.0) / (n / 6.0);
  EXPECT_LT(chi2, 20.5);  // 5 degrees of freedom, p = 0.001
  EXPECT_EQ(r.UniformInt(4, 4), 4);
}

TEST(RandomStream, NormalHasUnitMomentsAndGaussianMass) {
  RandomStream r(77, 1, "normal");
  const int n = 200000;
  double sum = 0, sum2 = 0, sum4 = 0;
  int within1 = 0, within2 = 0;
  for (int i = 0; i < n; ++i) {
    const double x = r.Normal();
    sum += x;
    sum2 += x * x;
    sum4 += x * x * x * x;
    within1 += std::abs(x) < 1;
    within2 += std::abs(x) < 2;
  }
  EXPECT_NEAR(sum / n, 0.0, 5 / std::sqrt(n));
  EXPECT_NEAR(sum2 / n, 1.0, 5 * std::sqrt(2.0 / n));
  EXPECT_NEAR(sum4 / n, 3.0, 0.06);  // kurtosis of a Gaussian
  EXPECT_NEAR(static_cast<double>(within1) / n, 0.682689, 0.005);
  EXPECT_NEAR(static_cast<double>(within2) / n, 0.954500, 0.003);
  RandomStream s(77, 1, "scaled");
  double m = 0;
  for (int i = 0; i < 10000; ++i) m += s.Normal(5.0, 0.1);
  EXPECT_NEAR(m / 10000, 5.0, 0.005);
}

// Known answers: the exact sequences of the generators. Every dataset's scenes depend on
// them, so a change here (seeding, keying, transforms) changes every dataset: it must be
// deliberate, with these values and the goldens regenerated together.
TEST(RandomStream, KnownAnswersPinTheSequence) {
  RandomStream s(20240513, 7, "physics.drop");
  EXPECT_EQ(s.NextU64(), 0x2c882ec89890960cull);
  EXPECT_EQ(s.NextU64(), 0x0816a0bf2587a484ull);
  EXPECT_EQ(s.NextU64(), 0xbf5fcc48e376d23cull);
  EXPECT_DOUBLE_EQ(s.Normal(), 1.6216549636894084);
  EXPECT_DOUBLE_EQ(s.Normal(), 1.6505295952894725);  // the Box-Muller spare
  EXPECT_EQ(s.UniformInt(5, 25), 5);
}

TEST(PixelRng, KnownAnswersPinTheSequenceDerivedFromAStream) {
  PixelRng p(RandomStream(20240513, 7, "sensor.band.3").NextU64());
  EXPECT_EQ(p.NextU64(), 0x6ecf5a1da9d484c3ull);
  EXPECT_EQ(p.NextU64(), 0xa0ac379ec086971full);
  EXPECT_EQ(p.NextU64(), 0x6b67916210481813ull);
  EXPECT_DOUBLE_EQ(p.Normal(), 0.76082371373326829);
  EXPECT_DOUBLE_EQ(p.Normal(), 1.3501985730868156);
  EXPECT_FLOAT_EQ(p.QuickNormal(), -0.448929757f);
  EXPECT_EQ(HashKey(20240513, 7, 1, 0x52454e44), 0x10b68c837e3d1a83ull);
  EXPECT_EQ(MixBits(0), 0xe220a8397b1dcdafull);  // SplitMix64's first output from state 0
}

TEST(StableHash64, Fnv1aReferenceValues) {
  // Published FNV-1a 64-bit test vectors.
  EXPECT_EQ(StableHash64(""), 0xcbf29ce484222325ULL);
  EXPECT_EQ(StableHash64("a"), 0xaf63dc4c8601ec8cULL);
  EXPECT_EQ(StableHash64("foobar"), 0x85944171f73967e8ULL);
}

}  // namespace
}  // namespace bingrasp
