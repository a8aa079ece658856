#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <vector>

#include "handretarget/core/errors.h"
#include "handretarget/core/ops/dropout.h"
#include "handretarget/core/ops/elementwise.h"
#include "handretarget/core/ops/matmul.h"
#include "handretarget/core/ops/norm.h"
#include "handretarget/core/ops/reduce.h"
#include "handretarget/core/parallel.h"
#include "support/gradcheck.h"

using namespace handretarget;
using handretarget::testing::check_gradients;
using handretarget::testing::random_matrix;

namespace {
// Entries in [-1,-0.1] U [0.1,1]: away from the kink at 0 by more than the FD step.
Matrix away_from_zero(Index r, Index c, Rng& rng) {
  Matrix m = random_matrix(r, c, rng, 0.1, 1.0);
  for (Index i = 0; i < m.size(); ++i) {
    if (rng.uniform() < 0.5) m.data()[i] = -m.data()[i];
  }
  return m;
}
}  // namespace

TEST_CASE("binary elementwise ops: gradients, same shape and row broadcast", "[core][grad]") {
  Rng rng(1);
  for (bool bc : {false, true}) {
    const Matrix a = random_matrix(5, 4, rng);
    const Matrix b = random_matrix(bc ? 1 : 5, 4, rng);
    check_gradients([](const Inputs& in) { return add(in[0], in[1]); }, {a, b});
    check_gradients([](const Inputs& in) { return sub(in[0], in[1]); }, {a, b});
    check_gradients([](const Inputs& in) { return mul(in[0], in[1]); }, {a, b});
  }
}

TEST_CASE("binary ops reject shapes with both shapes in the message", "[core]") {
  Tensor a = Tensor::zeros(3, 4), b = Tensor::zeros(5, 2);
  CHECK_THROWS_WITH(add(a, b), Catch::Contains("add") && Catch::Contains("[3,4]") &&
                                   Catch::Contains("[5,2]"));
  CHECK_THROWS_AS(mul(a, b), ShapeError);
  CHECK_THROWS_WITH(matmul(a, b), "matmul: a is [3,4], b is [5,2]; a.cols must equal b.rows");
}

TEST_CASE("unary elementwise ops: values and gradients", "[core][grad]") {
  Rng rng(2);
  const Matrix a = away_from_zero(4, 6, rng);
  check_gradients([](const Inputs& in) { return scale(in[0], -1.5f); }, {a});
  check_gradients([](const Inputs& in) { return relu(in[0]); }, {a});
  check_gradients([](const Inputs& in) { return leaky_relu(in[0], 0.01f); }, {a});
  check_gradients([](const Inputs& in) { return square(in[0]); }, {a});

  Matrix v(1, 3);
  v << -2.0f, 0.5f, 3.0f;
  Tensor t(v);
  CHECK(leaky_relu(t).value()(0, 0) == Approx(-0.02f));
  CHECK(leaky_relu(t).value()(0, 2) == Approx(3.0f));
  CHECK(relu(t).value()(0, 0) == 0.0f);
}

TEST_CASE("matmul and linear: values and gradients", "[core][grad]") {
  Rng rng(3);
  Matrix a(2, 3), b(3, 2);
  a << 1, 2, 3, 4, 5, 6;
  b << 1, 0, 0, 1, 1, 1;
  Matrix expect(2, 2);
  expect << 4, 5, 10, 11;
  CHECK(matmul(Tensor(a), Tensor(b)).value().isApprox(expect));

  check_gradients([](const Inputs& in) { return matmul(in[0], in[1]); },
                  {random_matrix(4, 3, rng), random_matrix(3, 5, rng)});
  check_gradients([](const Inputs& in) { return linear(in[0], in[1], in[2]); },
                  {random_matrix(4, 3, rng), random_matrix(5, 3, rng), random_matrix(1, 5, rng)});
  check_gradients([](const Inputs& in) { return linear(in[0], in[1], Tensor()); },
                  {random_matrix(4, 3, rng), random_matrix(5, 3, rng)});
  // linear = x W^T + b
  Matrix w(2, 3), bias(1, 2);
  w << 1, 0, 0, 0, 1, 1;
  bias << 0.5f, -1;
  Matrix lexp(2, 2);
  lexp << 1.5f, 4, 4.5f, 10;
  CHECK(linear(Tensor(a), Tensor(w), Tensor(bias)).value().isApprox(lexp));
  CHECK_THROWS_AS(linear(Tensor(a), Tensor(Matrix::Zero(2, 4)), Tensor()), ShapeError);
}

TEST_CASE("reductions and losses: values and gradients", "[core][grad]") {
  Rng rng(4);
  const Matrix a = random_matrix(3, 4, rng);
  const Matrix t = random_matrix(3, 4, rng);
  check_gradients([](const Inputs& in) { return sum(in[0]); }, {a});
  check_gradients([](const Inputs& in) { return mean(in[0]); }, {a});
  check_gradients([](const Inputs& in) { return mse(in[0], in[1]); }, {a, t},
                  {.skip = {false, true}});
  RowVector w(4);
  w << 2, 1, 1, 0.5f;
  check_gradients([w](const Inputs& in) { return weighted_mse(in[0], in[1], w); }, {a, t},
                  {.skip = {false, true}});

  Matrix p(1, 2), q(1, 2);
  p << 1, 2;
  q << 0, 0;
  CHECK(mse(Tensor(p), Tensor(q)).item() == Approx(2.5f));  // (1 + 4) / 2
  RowVector w2(2);
  w2 << 2, 1;
  CHECK(weighted_mse(Tensor(p), Tensor(q), w2).item() == Approx(3.0f));  // (2 + 4) / 2
  CHECK_THROWS_AS(mse(Tensor(p), Tensor(Matrix::Zero(2, 1))), ShapeError);
}

TEST_CASE("batch_norm: training statistics, running update, eval mode, gradients", "[core][grad]") {
  Matrix x(4, 2);
  x << 1, 10, 2, 20, 3, 30, 4, 40;
  Tensor gamma = Tensor::constant(1, 2, 1.0f), beta = Tensor::zeros(1, 2);
  Matrix rm = Matrix::Zero(1, 2), rv = Matrix::Ones(1, 2);
  Tensor y = batch_norm(Tensor(x), gamma, beta, rm, rv, true);
  // column 0: mean 2.5, biased var 1.25 -> (1-2.5)/sqrt(1.25+1e-5)
  CHECK(y.value()(0, 0) == Approx(-1.5 / std::sqrt(1.25 + 1e-5)));
  CHECK(y.value()(3, 1) == Approx(15.0 / std::sqrt(125.0 + 1e-5)));
  // running: 0.9*0 + 0.1*2.5; var uses the unbiased estimate 1.25*4/3
  CHECK(rm(0, 0) == Approx(0.25f));
  CHECK(rv(0, 0) == Approx(0.9 + 0.1 * 1.25 * 4.0 / 3.0));
  Tensor ye = batch_norm(Tensor(x), gamma, beta, rm, rv, false);
  CHECK(ye.value()(0, 0) == Approx((1.0 - 0.25) / std::sqrt(rv(0, 0) + 1e-5)));
  CHECK(rm(0, 0) == Approx(0.25f));  // eval leaves the statistics alone

  Rng rng(5);
  for (bool training : {true, false}) {
    check_gradients(
        [training](const Inputs& in) {
          Matrix m = Matrix::Constant(1, 3, 0.2f), v = Matrix::Constant(1, 3, 0.8f);
          return batch_norm(in[0], in[1], in[2], m, v, training);
        },
        {random_matrix(6, 3, rng), random_matrix(1, 3, rng, 0.5, 1.5), random_matrix(1, 3, rng)});
  }
  CHECK_THROWS_AS(batch_norm(Tensor(Matrix::Zero(1, 2)), gamma, beta, rm, rv, true), ShapeError);
}

TEST_CASE("dropout mask: SplitMix64 from one key, exact thresholds, same for any thread count", "[core]") {
  // Reference written from Vigna's splitmix64.c: state += golden gamma, then the two xor-shift
  // multiplies; the entry is dropped when the output's top 24 bits as a float in [0, 1) are < p.
  const auto splitmix = [](std::uint64_t& state) {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  };
  for (const float p : {0.0f, 0.1f, 0.25f, 0.3f, 0.5f, 0.9f}) {
    Rng rng(123), keys(123);
    std::vector<float> mask(140011);  // above the two parts of 2^16 a split needs
    dropout_mask(mask.data(), static_cast<Index>(mask.size()), p, rng);
    std::uint64_t state = keys.next_u64();
    long dropped = 0;
    for (const float m : mask) {
      const float u = static_cast<float>(splitmix(state) >> 40) * 0x1.0p-24f;
      REQUIRE(m == (u < p ? 0.0f : 1.0f / (1.0f - p)));
      dropped += m == 0.0f;
    }
    CHECK(rng.next_u64() == keys.next_u64());  // exactly one draw per mask
    // 140011 Bernoulli(p) draws: within 5 standard deviations of the mean
    const double mean = p * 140011.0, sd = std::sqrt(140011.0 * p * (1.0 - p));
    CHECK(std::abs(static_cast<double>(dropped) - mean) <= 5.0 * sd + 1e-9);
    // Split over two threads (two parts), the mask is the same.
    std::vector<float> threaded(mask.size());
    Rng again(123);
    {
      ScopedThreads two(2);
      dropout_mask(threaded.data(), static_cast<Index>(threaded.size()), p, again);
    }
    CHECK(threaded == mask);
  }
}

TEST_CASE("dropout: seeded mask, scaling, eval identity, gradient", "[core][grad]") {
  Rng rng(6);
  const Matrix x = random_matrix(50, 40, rng, 0.5, 1.0);
  Rng r1(9), r2(9);
  Tensor a = dropout(Tensor(x), 0.3f, true, r1);
  Tensor b = dropout(Tensor(x), 0.3f, true, r2);
  CHECK(a.value() == b.value());
  Index zeros = 0;
  for (Index i = 0; i < x.size(); ++i) {
    const float v = a.value().data()[i];
    if (v == 0.0f) {
      ++zeros;
    } else {
      CHECK(v == Approx(x.data()[i] / 0.7f));
    }
  }
  CHECK(zeros > 500);  // 2000 entries at p = 0.3: 600 expected, sd ~20
  CHECK(zeros < 700);
  Rng r3(1);
  CHECK(dropout(Tensor(x), 0.3f, false, r3).value() == x);
  // Same seed each evaluation, so the mask is fixed and the op is linear in x.
  check_gradients(
      [](const Inputs& in) {
        Rng r(42);
        return dropout(in[0], 0.5f, true, r);
      },
      {random_matrix(4, 5, rng)});
}
