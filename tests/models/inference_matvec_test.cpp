// The packed dense kernels of the inference plans (lib/src/models/inference_matvec.h) against a
// plain double-precision reference, for the interface this build compiled as Native and for the
// portable one (the fallback of builds without AVX2/AVX-512), on sizes that are and are not
// multiples of the 16-output panel, one row and several, with and without bias, residual and
// LeakyReLU. Outputs past out must stay untouched.
#include <cmath>
#include <vector>

#include <catch2/catch.hpp>

#include "handretarget/core/random.h"
#include "models/inference_kernels.h"
#include "models/inference_matvec.h"

using namespace handretarget;
using inference::Act;
using inference::PackedDense;

namespace {

struct Case {
  Index in, out, rows;
  bool bias, residual;
  Act act;
};

template <class S>
void check_case(const Case& c, std::uint64_t seed) {
  CAPTURE(S::name, sizeof(typename S::V), c.in, c.out, c.rows, c.bias, c.residual, static_cast<int>(c.act));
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

  inference::dense_rows<S>(d, x.data(), c.rows, xs, y.data(), ys,
                           c.residual ? res.data() : nullptr, ys,
                           c.act, slope);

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

template <class S>
void check_all() {
  std::uint64_t seed = 1;
  for (Index in : {1, 4, 17, 64, 513})
    for (Index out : {1, 4, 17, 64, 513})
      for (Index rows : {1, 2, 3, 4, 5, 8}) {
        if (in * out * rows > 513 * 64 * 8) continue;  // keep the largest cases few
        check_case<S>({in, out, rows, true, false, Act::none}, seed++);
        check_case<S>({in, out, rows, false, true, Act::leaky_relu}, seed++);
        check_case<S>({in, out, rows, true, true, Act::leaky_relu}, seed++);
        check_case<S>({in, out, rows, true, false, Act::gelu}, seed++);
      }
  check_case<S>({513, 513, 1, true, false, Act::leaky_relu}, seed++);
  check_case<S>({512, 256, 1, true, false, Act::leaky_relu}, seed++);
  check_case<S>({128, 512, 1, true, false, Act::gelu}, seed++);
}

}  // namespace

TEST_CASE("Packed dense kernel of this build equals a plain reference on odd sizes",
          "[models][inference][matvec]") {
  INFO("native interface: " << inference::simd::Native::name);
  check_all<inference::simd::Native>();
}

TEST_CASE("Portable packed dense kernel equals a plain reference on odd sizes",
          "[models][inference][matvec]") {
  INFO("packet size " << inference::simd::Portable::kSize);
  check_all<inference::simd::Portable>();
}

TEST_CASE("Scalar packed dense kernel (no SIMD) equals a plain reference on odd sizes",
          "[models][inference][matvec]") {
  check_all<inference::simd::Scalar>();
}

#if defined(EIGEN_VECTORIZE_SSE)
// The portable build's kernel (4-float SSE packets), also on builds whose Portable is wider.
TEST_CASE("SSE packed dense kernel equals a plain reference on odd sizes",
          "[models][inference][matvec]") {
  check_all<inference::simd::Sse>();
}
#endif

#if defined(__AVX512F__) && defined(__AVX2__) && defined(__FMA__)
TEST_CASE("AVX2 packed dense kernel equals a plain reference on odd sizes",
          "[models][inference][matvec]") {
  check_all<inference::simd::Avx2>();
}
#endif

TEST_CASE("Packed dense kernel: LeakyReLU keeps the training graph's select at zero and NaN",
          "[models][inference][matvec]") {
  // One input, weight 1, no bias: y = leaky(x). The graph computes x > 0 ? x : x * slope.
  Matrix w(17, 1);
  w.setOnes();
  const PackedDense d(w, nullptr);
  const float xs[] = {0.0f, -0.0f, 2.0f, -2.0f, std::nanf("")};
  for (float x : xs) {
    std::vector<float> y(17), yp(17);
    inference::dense(d, &x, y.data(), nullptr, Act::leaky_relu, 0.5f);
    inference::dense<inference::simd::Portable>(d, &x, yp.data(), nullptr, Act::leaky_relu, 0.5f);
    const float want = x > 0.0f ? x : x * 0.5f;
    for (std::size_t i = 0; i < y.size(); ++i) {
      CAPTURE(x, i);
      if (std::isnan(want)) {
        CHECK(std::isnan(y[i]));
        CHECK(std::isnan(yp[i]));
      } else {
        CHECK(y[i] == want);
        CHECK(yp[i] == want);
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
  std::vector<float> x(static_cast<std::size_t>(n)), want, y(x.size()), yp(x.size());
  for (Index i = 0; i < n; ++i) x[static_cast<std::size_t>(i)] = -6.0f + 12.0f * float(i) / float(n - 1);
  want = x;
  inference::gelu_inplace(want.data(), n);
  inference::dense(d, x.data(), y.data(), nullptr, Act::gelu);
  inference::dense<inference::simd::Portable>(d, x.data(), yp.data(), nullptr, Act::gelu);
  for (std::size_t i = 0; i < y.size(); ++i) {
    CAPTURE(x[i]);
    CHECK(y[i] == Approx(want[i]).margin(1e-7).epsilon(1e-6));
    CHECK(yp[i] == Approx(want[i]).margin(1e-7).epsilon(1e-6));
  }
}
