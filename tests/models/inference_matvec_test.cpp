// The packed dense kernels of the inference plans (lib/src/core/inference_matvec.h, compiled in
// core/cpu/kernels_variant.cpp) against a plain double-precision reference, for every CPU variant
// this machine runs (baseline is the fallback of CPUs without AVX2/AVX-512), on sizes that are and
// are not multiples of the 16-output panel, one row and several, with and without bias, residual
// and LeakyReLU. Outputs past out must stay untouched.
#include <cmath>
#include <cstdint>
#include <vector>

#include <catch2/catch.hpp>

#include "handretarget/core/cpu.h"
#include "handretarget/core/random.h"
#include "core/inference_kernels.h"
#include "core/inference_matvec.h"

using namespace handretarget;
using inference::Act;
using inference::PackedDense;

namespace {

struct Case {
  Index in, out, rows;
  bool bias, residual;
  Act act;
};

void check_case(const cpu::KernelTable& kt, const Case& c, std::uint64_t seed) {
  CAPTURE(kt.name, c.in, c.out, c.rows, c.bias, c.residual, static_cast<int>(c.act));
  Rng rng(seed);
  auto u = [&] { return 2.0f * rng.uniform_float() - 1.0f; };
  Matrix w(c.out, c.in);
  for (Index i = 0; i < w.size(); ++i) w.data()[i] = u();
  std::vector<float> b(static_cast<std::size_t>(c.out));
  for (float& v : b) v = u();
  const PackedDense d(w, c.bias ? b.data() : nullptr);
  REQUIRE(d.in == c.in);
  REQUIRE(d.out == c.out);

  // Row strides a little wider than the rows, to check that strides are honoured.
  const Index xs = c.in + 3, ys = c.out + 5;
  std::vector<float> x(static_cast<std::size_t>(c.rows * xs));
  for (float& v : x) v = u();
  std::vector<float> res(static_cast<std::size_t>(c.rows * ys));
  for (float& v : res) v = u();
  constexpr float kSentinel = 12345.0f;
  std::vector<float> y(static_cast<std::size_t>(c.rows * ys), kSentinel);
  const float slope = 0.07f;

  inference::dense_rows(kt, d, x.data(), c.rows, xs, y.data(), ys,
                        c.residual ? res.data() : nullptr, ys, c.act, slope);

  float worst = 0.0f;
  for (Index t = 0; t < c.rows; ++t) {
    for (Index o = 0; o < c.out; ++o) {
      double sum = c.bias ? b[static_cast<std::size_t>(o)] : 0.0, mag = std::abs(sum);
      for (Index j = 0; j < c.in; ++j) {
        const double term = double(w(o, j)) * x[static_cast<std::size_t>(t * xs + j)];
        sum += term;
        mag += std::abs(term);
      }
      if (c.residual) {
        sum += res[static_cast<std::size_t>(t * ys + o)];
        mag += std::abs(res[static_cast<std::size_t>(t * ys + o)]);
      }
      if (c.act == Act::leaky_relu && !(sum > 0.0)) sum *= slope;
      if (c.act == Act::gelu) sum = 0.5 * sum * (1.0 + std::erf(sum / std::sqrt(2.0)));
      const float got = y[static_cast<std::size_t>(t * ys + o)];
      // float sums of in+2 terms: a few ulps of the sum of magnitudes.
      const double err = std::abs(got - sum) / std::max(1.0, mag);
      worst = std::max(worst, static_cast<float>(err));
    }
    for (Index o = c.out; o < ys; ++o) {
      CAPTURE(t, o);
      REQUIRE(y[static_cast<std::size_t>(t * ys + o)] == kSentinel);
    }
  }
  CAPTURE(worst);
  CHECK(worst <= 1e-6f * std::sqrt(static_cast<float>(c.in + 2)));
}

void check_all(const cpu::KernelTable& kt) {
  std::uint64_t seed = 1;
  for (Index in : {1, 4, 17, 64, 513})
    for (Index out : {1, 4, 17, 64, 513})
      for (Index rows : {1, 2, 3, 4, 5, 8}) {
        if (in * out * rows > 513 * 64 * 8) continue;  // keep the largest cases few
        check_case(kt, {in, out, rows, true, false, Act::none}, seed++);
        check_case(kt, {in, out, rows, false, true, Act::leaky_relu}, seed++);
        check_case(kt, {in, out, rows, true, true, Act::leaky_relu}, seed++);
        check_case(kt, {in, out, rows, true, false, Act::gelu}, seed++);
      }
  check_case(kt, {513, 513, 1, true, false, Act::leaky_relu}, seed++);
  check_case(kt, {512, 256, 1, true, false, Act::leaky_relu}, seed++);
  check_case(kt, {128, 512, 1, true, false, Act::gelu}, seed++);
}

}  // namespace

TEST_CASE("Packed dense kernel of every supported CPU variant equals a plain reference on odd sizes",
          "[models][inference][matvec][cpu]") {
  for (cpu::Variant v : cpu::supported_variants()) {
    INFO("variant " << cpu::name(v));
    check_all(cpu::kernels(v));
  }
}

TEST_CASE("Packed dense kernel: LeakyReLU keeps the training graph's select at zero and NaN",
          "[models][inference][matvec]") {
  // One input, weight 1, no bias: y = leaky(x). The graph computes x > 0 ? x : x * slope.
  Matrix w(17, 1);
  w.setOnes();
  const PackedDense d(w, nullptr);
  const float xs[] = {0.0f, -0.0f, 2.0f, -2.0f, std::nanf("")};
  for (float x : xs) {
    const float want = x > 0.0f ? x : x * 0.5f;
    for (cpu::Variant v : cpu::supported_variants()) {
      std::vector<float> y(17);
      inference::dense_rows(cpu::kernels(v), d, &x, 1, 1, y.data(), 17, nullptr, 0,
                            Act::leaky_relu, 0.5f);
      for (std::size_t i = 0; i < y.size(); ++i) {
        CAPTURE(cpu::name(v), x, i);
        if (std::isnan(want)) {
          CHECK(std::isnan(y[i]));
        } else {
          CHECK(y[i] == want);
        }
      }
    }
  }
}

TEST_CASE("Packed dense kernel: fused GELU equals the separate GELU pass of the graph formula",
          "[models][inference][matvec]") {
  // Identity weights and zero bias: y = gelu(x) against gelu_inplace over the same floats.
  const Index n = 37;
  Matrix w = Matrix::Identity(n, n);
  const PackedDense d(w, nullptr);
  std::vector<float> x(static_cast<std::size_t>(n)), want;
  for (Index i = 0; i < n; ++i) x[static_cast<std::size_t>(i)] = -6.0f + 12.0f * float(i) / float(n - 1);
  want = x;
  inference::gelu_inplace(want.data(), n);
  for (cpu::Variant v : cpu::supported_variants()) {
    std::vector<float> y(x.size());
    inference::dense_rows(cpu::kernels(v), d, x.data(), 1, n, y.data(), n, nullptr, 0, Act::gelu);
    for (std::size_t i = 0; i < y.size(); ++i) {
      CAPTURE(cpu::name(v), x[i]);
      // gelu_inplace is this build's Eigen erf (no FMA in the default build); the FMA variants
      // round erf's polynomials differently, by a few ulp of erf ~ -1 in the negative tail, where
      // 1 + erf(x) cancels: up to |x| / 2 * 8 ulp(1) absolute there (measured 1.6e-6 at x = -5).
      const double margin = v == cpu::Variant::baseline ? 1e-7 : 8.0 * 0.5 * 6.0 / (1 << 23);
      CHECK(y[i] == Approx(want[i]).margin(margin).epsilon(1e-6));
    }
  }
}

TEST_CASE("PackedArena: every layer's panels start on a 64-byte boundary in any build",
          "[models][inference][matvec]") {
  // Eigen aligns its buffers to 16 bytes only in a baseline x86-64 build; the AVX-512 kernel's
  // panel loads must not straddle cache lines. Eight arenas of odd sizes: a 16-byte aligned
  // buffer lands on a 64-byte boundary by chance in one case of four.
  for (Index in = 3; in < 11; ++in) {
    const Matrix w1 = Matrix::Ones(in + 2, in), w2 = Matrix::Ones(5, in + 2);
    PackedDense d1(w1, nullptr), d2(w2, nullptr);
    inference::PackedArena arena;
    arena.pack({&d1, &d2});
    CAPTURE(in);
    CHECK(reinterpret_cast<std::uintptr_t>(d1.weights()) % 64 == 0);
    CHECK(reinterpret_cast<std::uintptr_t>(d2.weights()) % 64 == 0);
    CHECK(d1.weights()[0] == 1.0f);
  }
}
