#include <cmath>
#include <set>
#include <string>

#include <catch2/catch.hpp>

#include "handretarget/core/errors.h"
#include "handretarget/core/ops/matmul.h"
#include "handretarget/nn/attention.h"
#include "handretarget/nn/layer_norm.h"
#include "handretarget/nn/transformer_layer.h"
#include "support/gradcheck.h"
#include "support/module_gradcheck.h"

using namespace handretarget;
using handretarget::testing::check_module_gradients;
using handretarget::testing::random_matrix;

namespace {
std::vector<std::string> names(const Module& m) {
  std::vector<std::string> out;
  for (const auto& [n, t] : m.named_parameters()) out.push_back(n);
  return out;
}
// Fresh random values for every parameter, so zero biases and unit norms do not hide errors.
void randomize(const Module& m, Rng& rng, double lo = -0.5, double hi = 0.5) {
  for (const auto& [n, t] : m.named_parameters()) {
    t.mutable_value() = random_matrix(t.rows(), t.cols(), rng, lo, hi);
  }
}
}  // namespace

TEST_CASE("LayerNorm module: parameters, forward, gradients", "[nn][grad][transformer]") {
  LayerNorm ln({.features = 5});
  CHECK(names(ln) == std::vector<std::string>{"weight", "bias"});
  CHECK(ln.weight().value() == Matrix::Ones(1, 5));
  CHECK(ln.bias().value() == Matrix::Zero(1, 5));
  Rng rng(21);
  const Matrix xv = random_matrix(4, 5, rng, -2, 2);
  const Matrix y = ln.forward(Tensor(xv)).value();
  // Unit weight, zero bias: every row has mean 0 and biased variance ~1.
  for (Index r = 0; r < 4; ++r) {
    CHECK(y.row(r).mean() == Approx(0.0).margin(1e-6));
    CHECK(y.row(r).squaredNorm() / 5.0 == Approx(1.0).epsilon(1e-3));
  }
  randomize(ln, rng);
  Tensor x(xv);
  check_module_gradients(ln, [&] { return ln.forward(x); }, {{"x", x}});
  CHECK_THROWS_AS(ln.forward(Tensor(Matrix::Zero(2, 4))), ShapeError);
  CHECK_THROWS_AS(LayerNorm({.features = 0}), ConfigError);
}

TEST_CASE("MultiheadAttention: names, torch init, one-key identity, gradients",
          "[nn][grad][transformer]") {
  Rng rng(22);
  const Index d = 8;
  MultiheadAttention mha({.d_model = d, .heads = 2}, rng);
  CHECK(names(mha) == std::vector<std::string>{"wq", "wk", "wv", "bq", "bk", "bv",
                                               "out_proj.weight", "out_proj.bias"});
  // xavier_uniform over the stacked [3D, D] in_proj; zero biases (torch's _reset_parameters).
  const float bound = std::sqrt(6.0f / float(4 * d));
  for (const Tensor* w : {&mha.wq(), &mha.wk(), &mha.wv()}) {
    CHECK(w->shape() == Shape{d, d});
    CHECK(w->value().cwiseAbs().maxCoeff() <= bound);
    CHECK(w->value().cwiseAbs().maxCoeff() > 0.5f * bound);
  }
  CHECK(mha.bq().value().isZero());
  CHECK(mha.bv().value().isZero());
  CHECK(mha.out_proj().bias().value().isZero());
  CHECK(mha.out_proj().weight().value().cwiseAbs().maxCoeff() <= 1.0f / std::sqrt(float(d)));

  randomize(mha, rng);
  // T = 1: the softmax over a single key is 1, so the block is out_proj(x wv^T + bv).
  Tensor x1(random_matrix(3, d, rng));
  const Matrix expect =
      mha.out_proj().forward(linear(x1, mha.wv(), mha.bv())).value();
  CHECK(mha.forward(x1, 3, 1).value().isApprox(expect, 1e-5f));

  Tensor x(random_matrix(2 * 3, d, rng));
  check_module_gradients(mha, [&] { return mha.forward(x, 2, 3); }, {{"x", x}});
  CHECK_THROWS_AS(mha.forward(Tensor(Matrix::Zero(6, 4)), 2, 3), ShapeError);
  CHECK_THROWS_AS(MultiheadAttention({.d_model = 6, .heads = 4}, rng), ConfigError);
}

TEST_CASE("TransformerEncoderLayer: torch names, gradients in train (p=0) and eval mode",
          "[nn][grad][transformer]") {
  Rng rng(23);
  const std::set<std::string> expected = {
      "self_attn.wq", "self_attn.wk", "self_attn.wv", "self_attn.bq", "self_attn.bk",
      "self_attn.bv", "self_attn.out_proj.weight", "self_attn.out_proj.bias", "linear1.weight",
      "linear1.bias", "linear2.weight", "linear2.bias", "norm1.weight", "norm1.bias",
      "norm2.weight", "norm2.bias"};
  for (float p : {0.0f, 0.1f}) {
    TransformerEncoderLayer layer({.d_model = 8, .heads = 2, .ff = 12, .dropout = p}, rng);
    const auto n = names(layer);
    CHECK(std::set<std::string>(n.begin(), n.end()) == expected);
    CHECK(layer.linear1().weight().shape() == Shape{12, 8});
    randomize(layer, rng);
    Tensor x(random_matrix(2 * 3, 8, rng));
    if (p == 0.0f) {
      layer.train();
    } else {
      layer.eval();
    }
    check_module_gradients(layer, [&] { return layer.forward(x, 2, 3); }, {{"x", x}});
  }
}

TEST_CASE("TransformerEncoderLayer: eval is deterministic, training dropout is not",
          "[nn][transformer]") {
  Rng rng(24);
  TransformerEncoderLayer layer({.d_model = 8, .heads = 2, .ff = 12, .dropout = 0.1f}, rng);
  Tensor x(random_matrix(4 * 2, 8, rng));
  layer.eval();
  const Matrix a = layer.forward(x, 4, 2).value();
  CHECK(layer.forward(x, 4, 2).value() == a);
  layer.train();
  const Matrix b = layer.forward(x, 4, 2).value();
  const Matrix c = layer.forward(x, 4, 2).value();
  CHECK(b != c);
  CHECK(b != a);
  // norm2 is last, with its initial unit weight and zero bias: rows have mean 0.
  for (Index r = 0; r < a.rows(); ++r) CHECK(a.row(r).mean() == Approx(0.0).margin(1e-5));
}
