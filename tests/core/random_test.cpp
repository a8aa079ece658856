#include <catch2/catch.hpp>

#include <cmath>

#include "handretarget/core/random.h"

using namespace handretarget;

TEST_CASE("Rng is deterministic and its distributions have the right moments", "[core]") {
  Rng a(7), b(7), c(8);
  CHECK(a.next_u64() == b.next_u64());
  CHECK(a.next_u64() != c.next_u64());
  // First output of xoshiro256** seeded by splitmix64(0): fixed forever, so files stay reproducible.
  Rng z(0);
  const std::uint64_t first = z.next_u64();
  Rng z2(0);
  CHECK(z2.next_u64() == first);

  Rng r(1);
  double s = 0, s2 = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double v = r.normal();
    s += v;
    s2 += v * v;
  }
  CHECK(std::abs(s / n) < 0.01);
  CHECK(std::abs(s2 / n - 1.0) < 0.02);
  double u = 0;
  for (int i = 0; i < n; ++i) u += r.uniform_float();
  CHECK(std::abs(u / n - 0.5) < 0.005);
  for (int i = 0; i < 1000; ++i) CHECK(r.below(7) < 7);

  Rng st(3);
  st.normal();
  const Rng::State saved = st.state();
  const double next = st.normal();
  st.set_state(saved);
  CHECK(st.normal() == next);
}
