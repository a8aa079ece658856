#include <cmath>

#include <catch2/catch.hpp>

#include "handretarget/core/errors.h"
#include "handretarget/core/ops/activation.h"
#include "handretarget/core/ops/attention.h"
#include "handretarget/core/ops/matmul.h"
#include "handretarget/core/ops/norm.h"
#include "handretarget/core/ops/shape_ops.h"
#include "handretarget/core/ops/softmax.h"
#include "support/gradcheck.h"

using namespace handretarget;
using handretarget::testing::check_gradients;
using handretarget::testing::random_matrix;

namespace {
Matrix mat(Index r, Index c, std::initializer_list<float> v) {
  Matrix m(r, c);
  Index i = 0;
  for (float x : v) m.data()[i++] = x;
  return m;
}

// Attention for one (sample, head) block, composed from matmul and softmax_rows: the reference
// the fused op is compared with.
Matrix naive_attention(const Matrix& q, const Matrix& k, const Matrix& v, Index batch, Index seq,
                       Index heads, bool causal) {
  const Index dh = q.cols() / heads;
  Matrix out(q.rows(), q.cols());
  for (Index b = 0; b < batch; ++b) {
    for (Index h = 0; h < heads; ++h) {
      Matrix qb = q.block(b * seq, h * dh, seq, dh), kb = k.block(b * seq, h * dh, seq, dh);
      Matrix s = matmul(Tensor(qb), Tensor(Matrix(kb.transpose()))).value() / std::sqrt(float(dh));
      if (causal) {
        for (Index i = 0; i < seq; ++i)
          for (Index j = i + 1; j < seq; ++j) s(i, j) = -1e30f;
      }
      Matrix p = softmax_rows(Tensor(s)).value();
      out.block(b * seq, h * dh, seq, dh) = p * v.block(b * seq, h * dh, seq, dh);
    }
  }
  return out;
}
}  // namespace

TEST_CASE("gelu: exact erf form, values and gradient", "[core][grad][transformer]") {
  Tensor x(mat(1, 4, {-1.0f, 0.0f, 1.0f, 2.0f}));
  const Matrix y = gelu(x).value();
  // x * Phi(x): Phi(-1) = 0.158655254, Phi(1) = 0.841344746, Phi(2) = 0.977249868
  CHECK(y(0, 0) == Approx(-0.158655254f));
  CHECK(y(0, 1) == 0.0f);
  CHECK(y(0, 2) == Approx(0.841344746f));
  CHECK(y(0, 3) == Approx(1.954499736f));
  Rng rng(11);
  check_gradients([](const Inputs& in) { return gelu(in[0]); }, {random_matrix(4, 5, rng, -3, 3)});
}

TEST_CASE("layer_norm: per-row biased statistics, affine, gradients", "[core][grad][transformer]") {
  Tensor x(mat(2, 3, {1, 2, 3, -2, 0, 8}));
  Tensor gamma(mat(1, 3, {1, 2, 0.5f})), beta(mat(1, 3, {0, 1, -1}));
  const Matrix y = layer_norm(x, gamma, beta).value();
  // row 0: mean 2, biased var 2/3
  const double r0 = 1.0 / std::sqrt(2.0 / 3.0 + 1e-5);
  CHECK(y(0, 0) == Approx(-r0));
  CHECK(y(0, 1) == Approx(1.0));
  CHECK(y(0, 2) == Approx(0.5 * r0 - 1.0));
  // row 1: mean 2, deviations -4, -2, 6, biased var 56/3
  const double r1 = 1.0 / std::sqrt(56.0 / 3.0 + 1e-5);
  CHECK(y(1, 0) == Approx(-4.0 * r1));
  CHECK(y(1, 2) == Approx(0.5 * 6.0 * r1 - 1.0));

  Rng rng(12);
  check_gradients([](const Inputs& in) { return layer_norm(in[0], in[1], in[2]); },
                  {random_matrix(5, 6, rng, -2, 2), random_matrix(1, 6, rng, 0.5, 1.5),
                   random_matrix(1, 6, rng)});
  CHECK_THROWS_WITH(layer_norm(x, Tensor(Matrix::Ones(1, 2)), beta),
                    Catch::Contains("layer_norm") && Catch::Contains("[2,3]") &&
                        Catch::Contains("[1,2]"));
}

TEST_CASE("softmax_rows: values, stability at large inputs, gradient", "[core][grad][transformer]") {
  const Matrix y = softmax_rows(Tensor(mat(2, 3, {0, std::log(2.0f), std::log(3.0f), 1000, 1001, -1e4f}))).value();
  CHECK(y(0, 0) == Approx(1.0 / 6.0));
  CHECK(y(0, 1) == Approx(2.0 / 6.0));
  CHECK(y(0, 2) == Approx(3.0 / 6.0));
  const double e = std::exp(1.0);
  CHECK(y(1, 0) == Approx(1.0 / (1.0 + e)));
  CHECK(y(1, 1) == Approx(e / (1.0 + e)));
  CHECK(y(1, 2) == 0.0f);
  CHECK(std::isfinite(y(1, 0)));
  Rng rng(13);
  check_gradients([](const Inputs& in) { return softmax_rows(in[0]); },
                  {random_matrix(4, 5, rng, -2, 2)});
}

TEST_CASE("reshape, slice_cols, concat_cols, add_row_table: values, gradients, errors",
          "[core][grad][transformer]") {
  // [B=2, T*D=2*2] <-> [B*T=4, D=2]: row b*T + t is frame t of sample b.
  Tensor x(mat(2, 4, {1, 2, 3, 4, 5, 6, 7, 8}));
  const Matrix r = reshape(x, 4, 2).value();
  CHECK(r == mat(4, 2, {1, 2, 3, 4, 5, 6, 7, 8}));
  CHECK(reshape(reshape(x, 4, 2), 2, 4).value() == x.value());
  CHECK(slice_cols(x, 1, 2).value() == mat(2, 2, {2, 3, 6, 7}));
  CHECK(concat_cols({slice_cols(x, 0, 1), slice_cols(x, 3, 1)}).value() == mat(2, 2, {1, 4, 5, 8}));
  const Matrix table = mat(2, 2, {10, 20, 30, 40});
  CHECK(add_row_table(reshape(x, 4, 2), table).value() ==
        mat(4, 2, {11, 22, 33, 44, 15, 26, 37, 48}));

  Rng rng(14);
  check_gradients([](const Inputs& in) { return reshape(in[0], 6, 2); }, {random_matrix(3, 4, rng)});
  check_gradients([](const Inputs& in) { return slice_cols(in[0], 1, 2); }, {random_matrix(3, 4, rng)});
  check_gradients([](const Inputs& in) { return concat_cols({in[0], in[1], in[0]}); },
                  {random_matrix(3, 2, rng), random_matrix(3, 1, rng)});
  const Matrix t3 = random_matrix(3, 2, rng);
  check_gradients([t3](const Inputs& in) { return add_row_table(in[0], t3); },
                  {random_matrix(6, 2, rng)});

  CHECK_THROWS_WITH(reshape(x, 3, 3), Catch::Contains("reshape") && Catch::Contains("[2,4]") &&
                                          Catch::Contains("[3,3]"));
  CHECK_THROWS_AS(slice_cols(x, 3, 2), ShapeError);
  CHECK_THROWS_AS(concat_cols({x, Tensor(Matrix::Zero(3, 1))}), ShapeError);
  CHECK_THROWS_AS(add_row_table(x, Matrix::Zero(3, 4)), ShapeError);
}

TEST_CASE("attention: hand-computed values, one head, T = 2", "[core][transformer]") {
  // d = 1 so the scale is 1. Query 0 sees scores [1, 2]; query 1 sees [0, 0].
  Tensor q(mat(2, 1, {1, 0})), k(mat(2, 1, {1, 2})), v(mat(2, 1, {10, 20}));
  const double e = std::exp(1.0);
  const Matrix y = attention(q, k, v, 1, 2, 1).value();
  CHECK(y(0, 0) == Approx(10.0 / (1.0 + e) + 20.0 * e / (1.0 + e)));
  CHECK(y(1, 0) == Approx(15.0));
  // Causal: query 0 sees only key 0.
  const Matrix yc = attention(q, k, v, 1, 2, 1, {.causal = true}).value();
  CHECK(yc(0, 0) == Approx(10.0));
  CHECK(yc(1, 0) == Approx(15.0));
  // dh = 4 scales the scores by 1/2: q.k = 4 -> 2 for key 1, 0 for key 0.
  Tensor q4(mat(2, 4, {1, 1, 1, 1, 0, 0, 0, 0})), k4(mat(2, 4, {0, 0, 0, 0, 1, 1, 1, 1}));
  Tensor v4(mat(2, 4, {1, 0, 0, 0, 0, 1, 0, 0}));
  const Matrix y4 = attention(q4, k4, v4, 1, 2, 1).value();
  const double e2 = std::exp(2.0);
  CHECK(y4(0, 0) == Approx(1.0 / (1.0 + e2)));
  CHECK(y4(0, 1) == Approx(e2 / (1.0 + e2)));
}

TEST_CASE("attention: matches the composed reference, multi-head, batches, masks",
          "[core][transformer]") {
  Rng rng(15);
  const Index batch = 3, seq = 4, heads = 2, d = 6;
  const Matrix q = random_matrix(batch * seq, d, rng, -2, 2);
  const Matrix k = random_matrix(batch * seq, d, rng, -2, 2);
  const Matrix v = random_matrix(batch * seq, d, rng);
  for (bool causal : {false, true}) {
    const Matrix y =
        attention(Tensor(q), Tensor(k), Tensor(v), batch, seq, heads, {.causal = causal}).value();
    CHECK(y.isApprox(naive_attention(q, k, v, batch, seq, heads, causal), 1e-5f));
  }
  // One key: every weight is 1, so the output is v whatever q and k are.
  const Matrix y1 = attention(Tensor(q), Tensor(k), Tensor(v), batch * seq, 1, heads).value();
  CHECK(y1 == v);
  CHECK_THROWS_WITH(attention(Tensor(q), Tensor(k), Tensor(v), batch, seq, 4),
                    Catch::Contains("attention") && Catch::Contains("heads"));
  CHECK_THROWS_AS(attention(Tensor(q), Tensor(Matrix::Zero(2, 6)), Tensor(v), batch, seq, 2),
                  ShapeError);
  CHECK_THROWS_AS(attention(Tensor(q), Tensor(k), Tensor(v), 2, seq, 2), ShapeError);
}

TEST_CASE("attention: gradients, with and without mask and dropout", "[core][grad][transformer]") {
  Rng rng(16);
  const Index batch = 2, seq = 3, heads = 2, d = 4;
  const std::vector<Matrix> qkv = {random_matrix(batch * seq, d, rng, -1.5, 1.5),
                                   random_matrix(batch * seq, d, rng, -1.5, 1.5),
                                   random_matrix(batch * seq, d, rng)};
  for (bool causal : {false, true}) {
    check_gradients(
        [causal](const Inputs& in) {
          return attention(in[0], in[1], in[2], batch, seq, heads, {.causal = causal});
        },
        qkv);
  }
  // A fresh generator with a fixed seed on every call keeps the mask fixed across evaluations.
  check_gradients(
      [](const Inputs& in) {
        Rng r(7);
        return attention(in[0], in[1], in[2], batch, seq, heads,
                         {.dropout = 0.3f, .training = true, .rng = &r});
      },
      qkv);
  // Self-attention: the same tensor as q, k and v accumulates three contributions.
  check_gradients([](const Inputs& in) { return attention(in[0], in[0], in[0], 1, 4, 2); },
                  {random_matrix(4, 4, rng, -1.5, 1.5)});
}
