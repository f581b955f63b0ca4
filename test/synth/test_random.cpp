// Deterministic random numbers.
#include "synth_test_util.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <set>

using namespace pcl_dgr::synth;

TEST_CASE("Rng streams are reproducible and distributions have the right moments", "[synth][random]")
{
  Rng a(42), b(42), c(43);
  int differ = 0;
  for (int i = 0; i < 100; ++i) {
    const std::uint64_t x = a.next();
    REQUIRE(x == b.next());
    differ += x != c.next();
  }
  CHECK(differ == 100);
  Rng r(7);
  const int n = 40000;
  double su = 0, sn = 0, sn2 = 0;
  std::set<int> ints;
  for (int i = 0; i < n; ++i) {
    const double u = r.uniform();
    REQUIRE(u >= 0.0);
    REQUIRE(u < 1.0);
    su += u;
    const double g = r.normal();
    sn += g;
    sn2 += g * g;
    const int k = r.uniformInt(-2, 3);
    REQUIRE(k >= -2);
    REQUIRE(k <= 3);
    ints.insert(k);
  }
  CHECK(su / n == Approx(0.5).margin(0.01));
  CHECK(sn / n == Approx(0.0).margin(0.02));
  CHECK(sn2 / n == Approx(1.0).margin(0.03));
  CHECK(ints.size() == 6);
}

TEST_CASE("Counter-based draws depend only on (key, counter)", "[synth][random]")
{
  CHECK(counterUniform(5, 9) == counterUniform(5, 9));
  CHECK(counterUniform(5, 9) != counterUniform(5, 10));
  CHECK(counterUniform(5, 9) != counterUniform(6, 9));
  CHECK(hashKey(1, 2) != hashKey(2, 1));
  double s = 0, s2 = 0;
  const int n = 40000;
  for (int i = 0; i < n; ++i) {
    const double g = counterNormal(11, static_cast<std::uint64_t>(i));
    s += g;
    s2 += g * g;
  }
  CHECK(s / n == Approx(0.0).margin(0.02));
  CHECK(s2 / n == Approx(1.0).margin(0.03));
}

TEST_CASE("normalQuantile inverts the normal CDF", "[synth][random]")
{
  for (double p : {1e-6, 0.001, 0.02, 0.1, 0.3, 0.5, 0.77, 0.975, 0.999, 1 - 1e-7}) {
    const double x = normalQuantile(p);
    const double cdf = 0.5 * std::erfc(-x / std::sqrt(2.0));
    CHECK(cdf == Approx(p).epsilon(1e-6));
  }
}
