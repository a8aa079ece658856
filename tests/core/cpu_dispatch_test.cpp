// Runtime CPU dispatch (handretarget/core/cpu.h, lib/src/core/cpu/): every variant this machine
// runs against a double-precision reference and against the baseline variant, and the choice of a
// variant from HANDRETARGET_CPU (tests/train/cpu_variants_test.cpp trains both models under each).
//
// Where the variants differ: avx2 and avx512 fuse multiply-adds (one rounding instead of two) and
// their GEMM sums a dot product in a different order from Eigen's (baseline); each is within a few
// ulp of the sum of magnitudes of the exact result, so the variants agree to float rounding, not
// bit for bit. Each variant on its own is deterministic (checked bit for bit).
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include "core/cpu/dispatch.h"
#include "handretarget/core/cpu.h"
#include "handretarget/core/errors.h"
#include "handretarget/core/random.h"

using namespace handretarget;

namespace {

std::vector<float> random_floats(std::size_t n, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<float> v(n);
  for (float& x : v) x = 2.0f * rng.uniform_float() - 1.0f;
  return v;
}

// C = (acc ? C0 : 0) + op(A) op(B) with the given layouts; returns the worst error relative to
// the sum of magnitudes (a float dot product of length k is within k ulp of that), or infinity
// if anything past column n changed. No Catch2 assertions: threads call it (Catch2 is not
// thread-safe).
double gemm_error(const cpu::KernelTable& kt, bool ta, bool tb, long m, long n, long k, bool acc,
                  std::vector<float>* out = nullptr) {
  const long lda = (ta ? m : k) + 3, ldb = (tb ? k : n) + 1, ldc = n + 5;
  const auto a = random_floats(static_cast<std::size_t>((ta ? k : m) * lda), 11 + m);
  const auto b = random_floats(static_cast<std::size_t>((tb ? n : k) * ldb), 23 + n);
  std::vector<float> c = random_floats(static_cast<std::size_t>(m * ldc), 31 + k);
  const std::vector<float> c0 = c;
  cpu::gemm(kt, ta, tb, m, n, k, a.data(), lda, b.data(), ldb, c.data(), ldc, acc);
  double worst = 0.0;
  for (long i = 0; i < m; ++i) {
    for (long j = 0; j < n; ++j) {
      double sum = acc ? c0[static_cast<std::size_t>(i * ldc + j)] : 0.0, mag = std::abs(sum);
      for (long p = 0; p < k; ++p) {
        const double av = a[static_cast<std::size_t>(ta ? p * lda + i : i * lda + p)];
        const double bv = b[static_cast<std::size_t>(tb ? j * ldb + p : p * ldb + j)];
        sum += av * bv;
        mag += std::abs(av * bv);
      }
      worst = std::max(worst, std::abs(c[static_cast<std::size_t>(i * ldc + j)] - sum) /
                                  std::max(mag, 1e-30));
    }
    for (long j = n; j < ldc; ++j) {  // past n: untouched
      if (c[static_cast<std::size_t>(i * ldc + j)] != c0[static_cast<std::size_t>(i * ldc + j)]) {
        return std::numeric_limits<double>::infinity();
      }
    }
  }
  if (out != nullptr) *out = c;
  return worst;
}

double check_gemm(const cpu::KernelTable& kt, bool ta, bool tb, long m, long n, long k, bool acc,
                  std::vector<float>* out = nullptr) {
  const double e = gemm_error(kt, ta, tb, m, n, k, acc, out);
  REQUIRE(std::isfinite(e));  // columns past n untouched
  return e;
}

}  // namespace

TEST_CASE("CPU dispatch: baseline is always supported, the active variant is one of them",
          "[core][cpu]") {
  const auto vs = cpu::supported_variants();
  REQUIRE(!vs.empty());
  CHECK(vs.front() == cpu::Variant::baseline);
  const cpu::Variant a = cpu::active();
  CHECK(cpu::supported(a));
  CHECK(std::string(cpu::kernels().name) == cpu::name(a));
  INFO("supported: " << vs.size() << ", active " << cpu::describe());
}

TEST_CASE("CPU dispatch: HANDRETARGET_CPU picks a variant or fails with a clear message",
          "[core][cpu]") {
  using V = cpu::Variant;
  const std::vector<V> all{V::baseline, V::avx2, V::avx512}, no512{V::baseline, V::avx2};
  CHECK(cpu::choose_variant(nullptr, all) == V::avx512);
  CHECK(cpu::choose_variant("", no512) == V::avx2);
  CHECK(cpu::choose_variant(nullptr, {V::baseline}) == V::baseline);
  CHECK(cpu::choose_variant("baseline", all) == V::baseline);
  CHECK(cpu::choose_variant("avx2", all) == V::avx2);
  CHECK(cpu::choose_variant("avx512", all) == V::avx512);
  CHECK_THROWS_MATCHES(cpu::choose_variant("avx512", no512), ConfigError,
                       Catch::Message("HANDRETARGET_CPU=avx512: this CPU (or build) cannot run it; "
                                      "it runs baseline, avx2; unset HANDRETARGET_CPU to pick the widest"));
  CHECK_THROWS_MATCHES(cpu::choose_variant("AVX2", all), ConfigError,
                       Catch::Message("HANDRETARGET_CPU=AVX2: unknown CPU variant; accepted: "
                                      "baseline, avx2, avx512 (this CPU: baseline, avx2, avx512)"));
}

TEST_CASE("CPU dispatch: ScopedVariant switches every kernel and restores the previous one",
          "[core][cpu]") {
  const cpu::Variant before = cpu::active();
  for (cpu::Variant v : cpu::supported_variants()) {
    cpu::ScopedVariant scope(v);
    CHECK(cpu::active() == v);
    CHECK(std::string(cpu::kernels().name) == cpu::name(v));
  }
  CHECK(cpu::active() == before);
}

TEST_CASE("GEMM of every supported variant equals a double reference, all layouts, odd sizes",
          "[core][cpu]") {
  for (cpu::Variant v : cpu::supported_variants()) {
    const cpu::KernelTable& kt = cpu::kernels(v);
    for (long m : {1L, 5L, 8L, 13L, 64L})
      for (long n : {1L, 7L, 16L, 33L, 40L})
        for (long k : {0L, 1L, 4L, 31L, 300L})  // 300 > the kernels' k block of 256
          for (int layout = 0; layout < 8; ++layout) {
            const bool ta = layout & 1, tb = layout & 2, acc = layout & 4;
            CAPTURE(cpu::name(v), m, n, k, ta, tb, acc);
            // k products of floats below 1 in magnitude: within k + 2 ulp of the magnitudes.
            CHECK(check_gemm(kt, ta, tb, m, n, k, acc) <= (k + 2) * 6e-8);
          }
  }
}

TEST_CASE("GEMM: each variant is deterministic and agrees with baseline to float rounding",
          "[core][cpu]") {
  std::vector<float> base;
  check_gemm(cpu::kernels(cpu::Variant::baseline), false, true, 64, 512, 256, true, &base);
  for (cpu::Variant v : cpu::supported_variants()) {
    std::vector<float> c1, c2;
    check_gemm(cpu::kernels(v), false, true, 64, 512, 256, true, &c1);
    check_gemm(cpu::kernels(v), false, true, 64, 512, 256, true, &c2);
    CAPTURE(cpu::name(v));
    CHECK(c1 == c2);
    double worst = 0.0;
    for (std::size_t i = 0; i < c1.size(); ++i) worst = std::max(worst, double(std::abs(c1[i] - base[i])));
    // Sums of 257 terms of magnitude <= 1 (|sum| ~ 10): a few ulp of 16.
    CHECK(worst <= 64 * 16 * 6e-8);
  }
}

// The GEMM packs into a per-thread buffer that is freed when the thread ends. On MinGW a
// thread_local with a destructor runs after its storage has been freed, which crashed most
// threads that had trained under Wine (a wild _aligned_free) once other threads had reused that
// memory: so threads end here while others allocate. LeakSanitizer checks the free.
TEST_CASE("GEMM: threads that used the packing buffer end cleanly while others allocate",
          "[core][cpu]") {
  for (cpu::Variant v : cpu::supported_variants()) {
    const cpu::KernelTable& kt = cpu::kernels(v);
    CAPTURE(cpu::name(v));
    constexpr int kThreads = 4;
    for (int round = 0; round < 8; ++round) {
      std::vector<double> worst(kThreads, 1.0);
      std::vector<std::thread> workers;
      for (int t = 0; t < kThreads; ++t) {
        workers.emplace_back([&, t] {
          // Small, then larger (the buffer grows), then small blocks like a training step's.
          const double small = gemm_error(kt, false, true, 5, 33, 31, false);
          const double large = gemm_error(kt, true, false, 64 + round + t, 40, 300, true);
          worst[static_cast<std::size_t>(t)] = std::max(small / 33, large / 302);
          std::vector<std::vector<float>> churn;
          for (int i = 0; i < 64; ++i) churn.emplace_back(static_cast<std::size_t>(8 + i), 1.0f);
        });
      }
      for (std::thread& w : workers) w.join();
      for (double w : worst) CHECK(w <= 6e-8);
    }
  }
}

TEST_CASE("Adam kernel of every supported variant follows torch's formula", "[core][cpu]") {
  const std::size_t n = 1037;  // not a multiple of any register width
  const auto g = random_floats(n, 5);
  for (cpu::Variant v : cpu::supported_variants()) {
    auto w = random_floats(n, 6), m = random_floats(n, 7), s = random_floats(n, 8);
    for (float& x : s) x = std::abs(x);
    const auto w0 = w, m0 = m, s0 = s;
    const float b1 = 0.9f, b2 = 0.999f, wd = 0.01f, step = 0.003f, isb = 1.7f, eps = 1e-8f;
    cpu::kernels(v).adam(w.data(), m.data(), s.data(), g.data(), static_cast<long>(n), b1, b2, wd,
                         step, isb, eps);
    for (std::size_t i = 0; i < n; ++i) {
      const double gi = double(g[i]) + wd * double(w0[i]);
      const double mi = b1 * double(m0[i]) + (1.0 - b1) * gi;
      const double vi = b2 * double(s0[i]) + (1.0 - b2) * gi * gi;
      const double wi = double(w0[i]) - step * mi / (std::sqrt(vi) * isb + eps);
      CAPTURE(cpu::name(v), i);
      CHECK(m[i] == Approx(mi).epsilon(1e-6).margin(1e-7));
      CHECK(s[i] == Approx(vi).epsilon(1e-6).margin(1e-7));
      CHECK(w[i] == Approx(wi).epsilon(1e-6).margin(1e-7));
    }
  }
}
