// The training graph's elementwise and normalisation kernels in the dispatch table (BatchNorm,
// LayerNorm, dropout masks and products, GELU and its gradient; lib/src/core/cpu/), every variant
// this machine runs against a double-precision reference computed here from the definitions,
// on sizes that are and are not multiples of any register width. Entries outside the block a
// kernel is given (row padding, the mask outside [b, e)) must stay untouched.
//
// Where the variants differ from the reference: sums in float (each column's sums keep the rows'
// order; LayerNorm's row sums go through the variant's register width first), FMA contractions on
// avx2/avx512, and GELU's erf and exp polynomials (Eigen's, a few ulp). Dropout masks and the
// elementwise product are integer / single-rounding operations and equal on every variant.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "core/cpu/dispatch.h"
#include "handretarget/core/cpu.h"
#include "handretarget/core/random.h"

using namespace handretarget;

namespace {

std::vector<float> uniform(std::size_t n, std::uint64_t seed, float lo, float hi) {
  Rng rng(seed);
  std::vector<float> v(n);
  for (float& x : v) x = lo + (hi - lo) * rng.uniform_float();
  return v;
}

constexpr float kPad = 12345.0f;  // written into padding columns; must survive every kernel

struct Block {
  long n, c, ld;
  std::vector<float> v;
  float at(long r, long j) const { return v[static_cast<std::size_t>(r * ld + j)]; }
};

// An [n, c] block in rows of ld floats, values in [lo, hi), padding = kPad.
Block block(long n, long c, long ld, std::uint64_t seed, float lo, float hi) {
  Block b{n, c, ld, uniform(static_cast<std::size_t>(n * ld), seed, lo, hi)};
  for (long r = 0; r < n; ++r)
    for (long j = c; j < ld; ++j) b.v[static_cast<std::size_t>(r * ld + j)] = kPad;
  return b;
}
Block empty_like(const Block& b) {
  Block o{b.n, b.c, b.ld, std::vector<float>(b.v.size(), kPad)};
  return o;
}
void check_padding(const Block& b) {
  for (long r = 0; r < b.n; ++r)
    for (long j = b.c; j < b.ld; ++j) REQUIRE(b.at(r, j) == kPad);
}

}  // namespace

TEST_CASE("BatchNorm kernels of every variant equal a double reference", "[core][cpu]") {
  for (cpu::Variant v : cpu::supported_variants()) {
    const cpu::KernelTable& kt = cpu::kernels(v);
    for (long n : {2L, 5L, 64L})
      for (long c : {1L, 7L, 16L, 33L, 300L}) {  // 300 > the backward's column block of 256
        CAPTURE(cpu::name(v), n, c);
        const long ld = c + 3;
        // An offset much larger than the spread: a one-pass variance would lose it.
        const Block x = block(n, c, ld, 3 + n + c, 4.0f, 6.0f);
        const auto gamma = uniform(static_cast<std::size_t>(c), 5, 0.5f, 1.5f);
        const auto beta = uniform(static_cast<std::size_t>(c), 6, -1.0f, 1.0f);
        std::vector<float> mean(static_cast<std::size_t>(c)), var(mean.size()), rstd(mean.size());
        kt.column_mean_var(x.v.data(), n, c, ld, mean.data(), var.data());
        std::vector<double> rm(mean.size()), rv(mean.size());
        for (long j = 0; j < c; ++j) {
          double s = 0.0, ss = 0.0;
          for (long r = 0; r < n; ++r) s += x.at(r, j);
          const double mu = s / double(n);
          for (long r = 0; r < n; ++r) ss += (x.at(r, j) - mu) * (x.at(r, j) - mu);
          rm[static_cast<std::size_t>(j)] = mu;
          rv[static_cast<std::size_t>(j)] = ss / double(n);
          // n sums of values below 6: within n ulp of 6 for the mean, and the centred values'
          // error (that of the mean) times their spread for the variance.
          CHECK(std::abs(mean[static_cast<std::size_t>(j)] - mu) <= double(n) * 6.0 * 1.2e-7);
          CHECK(std::abs(var[static_cast<std::size_t>(j)] - ss / double(n)) <=
                1e-6 + 1e-5 * ss / double(n));
        }
        for (std::size_t j = 0; j < rstd.size(); ++j) rstd[j] = 1.0f / std::sqrt(var[j] + 1e-5f);

        Block xhat = empty_like(x), out = empty_like(x), out_eval = empty_like(x);
        kt.batch_norm_apply(x.v.data(), n, c, ld, mean.data(), rstd.data(), gamma.data(),
                            beta.data(), xhat.v.data(), out.v.data());
        kt.batch_norm_apply(x.v.data(), n, c, ld, mean.data(), rstd.data(), gamma.data(),
                            beta.data(), nullptr, out_eval.v.data());
        check_padding(xhat);
        check_padding(out);
        check_padding(out_eval);
        for (long r = 0; r < n; ++r)
          for (long j = 0; j < c; ++j) {
            const auto k = static_cast<std::size_t>(j);
            const double h = (double(x.at(r, j)) - mean[k]) * rstd[k];
            const double o = h * gamma[k] + beta[k];
            // |x - mean| <= 2 with one rounding, times rstd (<= ~300 for two equal rows).
            const double tol = 1e-6 * (1.0 + std::abs(h));
            CHECK(std::abs(xhat.at(r, j) - h) <= tol);
            CHECK(std::abs(out.at(r, j) - o) <= 2 * tol);
            CHECK(std::abs(out_eval.at(r, j) - o) <= 2 * tol);
          }

        // Backward from g, in training (batch statistics) and eval, with every output optional.
        const Block g = block(n, c, ld, 9 + c, -1.0f, 1.0f);
        for (int mode = 0; mode < 4; ++mode) {
          const bool batch_stats = mode & 1, params = mode & 2;
          CAPTURE(batch_stats, params);
          std::vector<float> dgamma(static_cast<std::size_t>(c), kPad), dbeta(dgamma);
          Block dx = empty_like(x);
          kt.batch_norm_backward(g.v.data(), xhat.v.data(), n, c, ld, gamma.data(), rstd.data(),
                                 batch_stats, params ? dgamma.data() : nullptr,
                                 params ? dbeta.data() : nullptr, dx.v.data());
          check_padding(dx);
          for (long j = 0; j < c; ++j) {
            const auto k = static_cast<std::size_t>(j);
            double sg = 0.0, sgx = 0.0, mag = 0.0;
            for (long r = 0; r < n; ++r) {
              sg += g.at(r, j);
              sgx += double(g.at(r, j)) * xhat.at(r, j);
              mag += std::abs(double(g.at(r, j)) * xhat.at(r, j)) + std::abs(g.at(r, j));
            }
            if (params) {
              CHECK(std::abs(dgamma[k] - sgx) <= 1e-7 * double(n) * mag + 1e-7);
              CHECK(std::abs(dbeta[k] - sg) <= 1e-7 * double(n) * mag + 1e-7);
            } else {
              CHECK(dgamma[k] == kPad);
              CHECK(dbeta[k] == kPad);
            }
            for (long r = 0; r < n; ++r) {
              const double d = double(g.at(r, j)) * gamma[k];
              const double want = batch_stats ? rstd[k] * (d - xhat.at(r, j) * sgx * gamma[k] / double(n) -
                                                           sg * gamma[k] / double(n))
                                              : rstd[k] * d;
              CHECK(std::abs(dx.at(r, j) - want) <= 1e-6 * rstd[k] * (1.0 + mag));
            }
          }
        }
      }
  }
}

TEST_CASE("LayerNorm kernels of every variant equal a double reference", "[core][cpu]") {
  for (cpu::Variant v : cpu::supported_variants()) {
    const cpu::KernelTable& kt = cpu::kernels(v);
    for (long rows : {1L, 3L, 64L})
      for (long c : {1L, 3L, 16L, 40L, 67L}) {
        CAPTURE(cpu::name(v), rows, c);
        const Block x = block(rows, c, c, 17 + rows + c, -3.0f, 5.0f);
        const auto gamma = uniform(static_cast<std::size_t>(c), 18, 0.5f, 1.5f);
        const auto beta = uniform(static_cast<std::size_t>(c), 19, -1.0f, 1.0f);
        const float eps = 1e-5f;
        Block xhat = empty_like(x), out = empty_like(x);
        std::vector<float> rstd(static_cast<std::size_t>(rows));
        kt.layer_norm_forward(x.v.data(), rows, c, gamma.data(), beta.data(), eps, xhat.v.data(),
                              rstd.data(), out.v.data());
        for (long r = 0; r < rows; ++r) {
          double s = 0.0, ss = 0.0;
          for (long j = 0; j < c; ++j) s += x.at(r, j);
          const double mu = s / double(c);
          for (long j = 0; j < c; ++j) ss += (x.at(r, j) - mu) * (x.at(r, j) - mu);
          const double rs = 1.0 / std::sqrt(ss / double(c) + eps);
          // c = 1: var 0, rstd = 1 / sqrt(eps); the centred value is exactly 0 either way.
          CHECK(std::abs(rstd[static_cast<std::size_t>(r)] - rs) <= 1e-5 * rs);
          for (long j = 0; j < c; ++j) {
            const double h = (x.at(r, j) - mu) * rs;
            const auto k = static_cast<std::size_t>(j);
            CHECK(std::abs(xhat.at(r, j) - h) <= 1e-5 * (1.0 + std::abs(h)));
            CHECK(std::abs(out.at(r, j) - (h * gamma[k] + beta[k])) <= 2e-5 * (1.0 + std::abs(h)));
          }
        }
        const Block g = block(rows, c, c, 23 + c, -1.0f, 1.0f);
        for (int params = 0; params < 2; ++params) {
          std::vector<float> dgamma(static_cast<std::size_t>(c), kPad), dbeta(dgamma);
          Block dx = empty_like(x);
          kt.layer_norm_backward(g.v.data(), xhat.v.data(), rstd.data(), rows, c, gamma.data(),
                                 params ? dgamma.data() : nullptr, params ? dbeta.data() : nullptr,
                                 dx.v.data());
          for (long j = 0; j < c && params; ++j) {
            double sg = 0.0, sgx = 0.0, mag = 0.0;
            for (long r = 0; r < rows; ++r) {
              sg += g.at(r, j);
              sgx += double(g.at(r, j)) * xhat.at(r, j);
              mag += std::abs(g.at(r, j)) * (1.0 + std::abs(xhat.at(r, j)));
            }
            CHECK(std::abs(dgamma[static_cast<std::size_t>(j)] - sgx) <= 1e-7 * double(rows) * mag + 1e-7);
            CHECK(std::abs(dbeta[static_cast<std::size_t>(j)] - sg) <= 1e-7 * double(rows) * mag + 1e-7);
          }
          if (!params) CHECK(dgamma[0] == kPad);
          for (long r = 0; r < rows; ++r) {
            double m1 = 0.0, m2 = 0.0, mag = 0.0;
            for (long j = 0; j < c; ++j) {
              const double d = double(g.at(r, j)) * gamma[static_cast<std::size_t>(j)];
              m1 += d;
              m2 += d * xhat.at(r, j);
              mag += std::abs(d) * (1.0 + std::abs(xhat.at(r, j)));
            }
            m1 /= double(c);
            m2 /= double(c);
            const double rs = rstd[static_cast<std::size_t>(r)];
            for (long j = 0; j < c; ++j) {
              const double d = double(g.at(r, j)) * gamma[static_cast<std::size_t>(j)];
              const double want = rs * (d - m1 - xhat.at(r, j) * m2);
              CHECK(std::abs(dx.at(r, j) - want) <= 1e-6 * rs * (1.0 + mag));
            }
          }
        }
      }
  }
}

TEST_CASE("Dropout mask kernel of every variant is SplitMix64's mask, bit for bit", "[core][cpu]") {
  const float p = 0.3f;
  const float keep_scale = 1.0f / (1.0f - p);
  std::uint32_t keep_bits;
  std::memcpy(&keep_bits, &keep_scale, sizeof keep_bits);
  const std::uint64_t threshold = static_cast<std::uint64_t>(std::ceil(p * 16777216.0f));
  const std::uint64_t key = 0x0123456789abcdefULL;
  const long n = 4099, b = 3, e = 4000;  // a range not aligned to any register width
  // The reference: SplitMix64 (Steele, Lea & Flood 2014) with state key + i * golden gamma, its
  // top 24 bits k kept when k >= ceil(p 2^24), i.e. u = k 2^-24 >= p.
  std::vector<float> want(static_cast<std::size_t>(n), -1.0f);
  long kept = 0;
  for (long i = b; i < e; ++i) {
    std::uint64_t z = key + 0x9e3779b97f4a7c15ULL * static_cast<std::uint64_t>(i + 1);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z = z ^ (z >> 31);
    const bool keep = (z >> 40) >= threshold;
    want[static_cast<std::size_t>(i)] = keep ? keep_scale : 0.0f;
    kept += keep;
  }
  CHECK(std::abs(double(kept) / double(e - b) - (1.0 - p)) < 0.03);
  for (cpu::Variant v : cpu::supported_variants()) {
    std::vector<float> mask(static_cast<std::size_t>(n), -1.0f);
    cpu::kernels(v).dropout_mask(mask.data(), b, e, key, threshold, keep_bits);
    CAPTURE(cpu::name(v));
    CHECK(mask == want);
  }
}

TEST_CASE("Elementwise product kernel of every variant is the float product", "[core][cpu]") {
  const std::size_t n = 1037;
  const auto a = uniform(n, 31, -2.0f, 2.0f), b = uniform(n, 32, -2.0f, 2.0f);
  for (cpu::Variant v : cpu::supported_variants()) {
    std::vector<float> out(n + 1, kPad);
    cpu::kernels(v).mul(a.data(), b.data(), out.data(), static_cast<long>(n));
    CAPTURE(cpu::name(v));
    for (std::size_t i = 0; i < n; ++i) CHECK(out[i] == a[i] * b[i]);  // one rounding, exact
    CHECK(out[n] == kPad);
  }
}

TEST_CASE("GELU kernels of every variant equal the double formula and its derivative",
          "[core][cpu]") {
  // A grid over the range the polynomials cover and past it: erf is clamped at |x / sqrt 2| = 4,
  // and exp(-x^2 / 2) reaches the clamp of exp's argument (-88.7) at |x| = 13.3, where 2^m is
  // 2^-128 (the scale is applied as two factors so that it stays representable).
  std::vector<float> x;
  for (int i = 0; i <= 400; ++i) x.push_back(-10.0f + 0.05f * float(i));
  for (float t : {-30.0f, -13.33f, -13.3f, 13.3f, 13.33f, 30.0f, 1e-8f, -1e-8f, 0.0f}) x.push_back(t);
  const std::size_t n = x.size();  // 410: not a multiple of any register width
  const auto g = uniform(n, 41, -1.0f, 1.0f);
  for (cpu::Variant v : cpu::supported_variants()) {
    std::vector<float> y(n + 1, kPad), d(n + 1, kPad);
    cpu::kernels(v).gelu(x.data(), y.data(), static_cast<long>(n));
    cpu::kernels(v).gelu_backward(x.data(), g.data(), d.data(), static_cast<long>(n));
    CHECK(y[n] == kPad);
    CHECK(d[n] == kPad);
    for (std::size_t i = 0; i < n; ++i) {
      const double xi = x[i];
      const double phi_cdf = 0.5 * (1.0 + std::erf(xi / std::sqrt(2.0)));
      const double pdf = std::exp(-0.5 * xi * xi) / std::sqrt(2.0 * M_PI);
      CAPTURE(cpu::name(v), xi);
      REQUIRE(std::isfinite(y[i]));
      REQUIRE(std::isfinite(d[i]));
      // Eigen's erf is a few ulp of 1 off in absolute terms (1 + erf cancels in the negative
      // tail, and the FMA variants round its polynomials differently): 8 ulp(1) / 2 times |x|.
      const double erf_abs = 8.0 * 0.5 / (1 << 23);
      CHECK(std::abs(y[i] - xi * phi_cdf) <= erf_abs * std::abs(xi) + 1e-6 * std::abs(xi * phi_cdf) + 1e-30);
      // exp's polynomial is within a few ulp relative; x phi(x) <= 0.25.
      const double want_d = (phi_cdf + xi * pdf) * g[i];
      CHECK(std::abs(d[i] - want_d) <= (erf_abs + 1e-6) * std::abs(g[i]) * (1.0 + std::abs(xi)));
    }
  }
}

TEST_CASE("Column sums and the squared-error loss kernels of every variant equal a double reference",
          "[core][cpu]") {
  for (cpu::Variant v : cpu::supported_variants()) {
    const cpu::KernelTable& kt = cpu::kernels(v);
    for (long n : {1L, 5L, 64L})
      for (long c : {1L, 7L, 40L, 300L}) {
        CAPTURE(cpu::name(v), n, c);
        const Block g = block(n, c, c + 2, 51 + n + c, -1.0f, 1.0f);
        std::vector<float> sums(static_cast<std::size_t>(c) + 1, kPad), acc(sums);
        for (float& a : acc) a = 0.5f;
        acc.back() = kPad;
        kt.column_sums(g.v.data(), n, c, g.ld, sums.data(), false);
        kt.column_sums(g.v.data(), n, c, g.ld, acc.data(), true);
        CHECK(sums.back() == kPad);
        CHECK(acc.back() == kPad);
        for (long j = 0; j < c; ++j) {
          double s = 0.0;
          for (long r = 0; r < n; ++r) s += g.at(r, j);
          CHECK(std::abs(sums[static_cast<std::size_t>(j)] - s) <= double(n) * 1.2e-7);
          CHECK(std::abs(acc[static_cast<std::size_t>(j)] - (s + 0.5)) <= double(n + 1) * 1.2e-7);
        }

        const auto pred = uniform(static_cast<std::size_t>(n * c), 61 + c, -2.0f, 2.0f);
        const auto target = uniform(pred.size(), 62 + n, -2.0f, 2.0f);
        const auto w = uniform(static_cast<std::size_t>(c), 63, 0.5f, 2.0f);
        for (int weighted = 0; weighted < 2; ++weighted) {
          CAPTURE(weighted);
          std::vector<float> diff(pred.size() + 1, kPad), grad(diff);
          const double s = kt.weighted_sq_diff(pred.data(), target.data(), weighted ? w.data() : nullptr,
                                               n, c, diff.data());
          const float scale = 0.37f;
          kt.scale_columns(diff.data(), weighted ? w.data() : nullptr, scale, n, c, grad.data());
          CHECK(diff.back() == kPad);
          CHECK(grad.back() == kPad);
          double want = 0.0;
          for (long r = 0; r < n; ++r)
            for (long j = 0; j < c; ++j) {
              const auto i = static_cast<std::size_t>(r * c + j);
              const double d = double(pred[i]) - double(target[i]);
              const double wj = weighted ? w[static_cast<std::size_t>(j)] : 1.0;
              want += d * d * wj;
              CHECK(diff[i] == pred[i] - target[i]);  // one rounding: exact
              CHECK(std::abs(grad[i] - d * wj * scale) <= 3e-7 * std::abs(d * wj * scale) + 1e-30);
            }
          // d = pred - target and each weighted square rounded in float (up to four roundings),
          // the sum in double.
          CHECK(std::abs(s - want) <= 4e-7 * want + 1e-12);
        }
      }
  }
}
