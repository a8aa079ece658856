// The module registry (nn/module.h): names with prefixes, parameters before buffers, counts,
// the training flag reaching every descendant, zero_grad, head roles, loaded-value checks.
#include <catch2/catch.hpp>

#include <limits>
#include <string>
#include <vector>

#include "handretarget/core/errors.h"
#include "handretarget/core/ops/reduce.h"
#include "handretarget/nn/batch_norm.h"
#include "handretarget/nn/layer_norm.h"
#include "handretarget/nn/module.h"
#include "nn/nn_test_util.h"

using namespace handretarget;
using namespace handretarget::test;

namespace {

struct Leaf : Module {
  Leaf(Index n) : stat(Matrix::Constant(1, n, 7.0f)) {
    w = register_parameter("w", Tensor::constant(2, n, 1.0f));
    register_buffer("stat", &stat);
  }
  Tensor w;
  Matrix stat;
};

struct Pair : Module {
  Pair() : a(3), b(2) {
    register_module("a", a);
    register_module("b", b);
    scale = register_parameter("scale", Tensor::constant(1, 1, 2.0f));
  }
  Leaf a, b;
  Tensor scale;
};

struct Root : Module {
  Root() {
    bias = register_parameter("bias", Tensor::zeros(1, 4));
    register_module("pair", pair);
    register_module("extra", extra);
  }
  Tensor bias;
  Pair pair;
  Leaf extra{1};
};

// Heads by role, under names a prefix rule would get wrong: the body is called "out" and one
// head sits inside a body module.
struct WithHeads : Module {
  WithHeads() {
    register_module("out", body);
    register_module("readout", readout, ModuleRole::kHead);
    register_module("tower", tower);
  }
  Leaf body{2};
  Pair readout;
  struct Tower : Module {
    Tower() {
      register_module("trunk", trunk);
      register_module("tip", tip, ModuleRole::kHead);
    }
    Leaf trunk{1}, tip{3};
  } tower;
};

// A BatchNorm and a LayerNorm two levels down, as a model holds them.
struct Norms : Module {
  Norms() {
    register_module("bn0", bn);
    register_module("block", block);
  }
  BatchNorm1d bn{BatchNormOptions{4}};
  struct Block : Module {
    Block() { register_module("norm2", norm); }
    LayerNorm norm{LayerNormOptions{3, 1e-5f}};
  } block;
};

}  // namespace

TEST_CASE("module roles: head parameters are those of the modules registered as heads, by any name",
          "[nn][module]") {
  WithHeads m;
  std::vector<std::string> heads;
  std::vector<const float*> data;
  for (const auto& [n, t] : m.named_head_parameters()) {
    heads.push_back(n);
    data.push_back(t.value().data());
  }
  // The whole head subtree (its own parameters and its children's), in registration order; the
  // body's "out" is not a head.
  CHECK(heads == std::vector<std::string>{"readout.scale", "readout.a.w", "readout.b.w", "tower.tip.w"});
  CHECK(data == std::vector<const float*>{m.readout.scale.value().data(), m.readout.a.w.value().data(),
                                          m.readout.b.w.value().data(), m.tower.tip.w.value().data()});
  Root no_heads;
  CHECK(no_heads.named_head_parameters().empty());
}

TEST_CASE("module registry: a child registered under \"\" is transparent", "[nn][module]") {
  struct Outer : Module {
    Outer() {
      register_module("", inner);
      register_module("tail", tail, ModuleRole::kHead);
    }
    Pair inner;
    Leaf tail{1};
  } m;
  CHECK(names(m) == std::vector<std::string>{"scale", "a.w", "b.w", "tail.w"});
  std::vector<std::string> buffers;
  for (const auto& [n, b] : m.named_buffers()) buffers.push_back(n);
  CHECK(buffers == std::vector<std::string>{"a.stat", "b.stat", "tail.stat"});
  CHECK(m.named_head_parameters().size() == 1);
  m.eval();
  CHECK_FALSE(m.inner.a.is_training());
}

TEST_CASE("module value checks: every module checks its own loaded values, named by its path", "[nn][module]") {
  Norms m;
  CHECK_NOTHROW(m.check_values(""));
  auto state = m.bn.named_state();
  REQUIRE(state[3].first == "running_var");
  (*state[3].second)(0, 2) = 0.0f;  // a zero variance is legal: eps keeps it finite
  CHECK_NOTHROW(m.check_values(""));
  (*state[3].second)(0, 2) = -0.25f;
  CHECK_THROWS_AS(m.check_values(""), ParseError);
  CHECK_THROWS_WITH(m.check_values(""), Catch::Contains("'bn0.running_var'") && Catch::Contains("-0.25") &&
                                            Catch::Contains("index 2") && Catch::Contains(">= 0"));
  CHECK_THROWS_WITH(m.check_values("model"), Catch::Contains("'model.bn0.running_var'"));
  (*state[3].second)(0, 2) = std::numeric_limits<float>::quiet_NaN();
  CHECK_THROWS_WITH(m.check_values(""), Catch::Contains("'bn0.running_var'") && Catch::Contains("nan"));
  // eps is fixed at construction; a module refuses one that is not finite and > 0, under its path.
  BatchNorm1d bad_bn(BatchNormOptions{4, 0.1f, -1.0f});
  CHECK_THROWS_WITH(bad_bn.check_values("bn3"), Catch::Contains("BatchNorm bn3") && Catch::Contains("eps -1"));
  LayerNorm bad_ln(LayerNormOptions{4, 0.0f});
  CHECK_THROWS_WITH(bad_ln.check_values("encoder.layers.1.norm2"),
                    Catch::Contains("LayerNorm encoder.layers.1.norm2") && Catch::Contains("eps 0"));
}

TEST_CASE("module registry: dotted names in registration order, own parameters first", "[nn][module]") {
  Root r;
  CHECK(names(r) == std::vector<std::string>{"bias", "pair.scale", "pair.a.w", "pair.b.w", "extra.w"});
  std::vector<std::string> buffers;
  for (const auto& [n, m] : r.named_buffers()) buffers.push_back(n);
  CHECK(buffers == std::vector<std::string>{"pair.a.stat", "pair.b.stat", "extra.stat"});
  // named_state: every parameter, then every buffer, pointing at the live storage.
  const auto state = r.named_state();
  REQUIRE(state.size() == 8);
  CHECK(state[1].first == "pair.scale");
  CHECK(state[5].first == "pair.a.stat");
  CHECK(state[5].second == &r.pair.a.stat);
  (*state[2].second)(0, 0) = 5.0f;
  CHECK(r.pair.a.w.value()(0, 0) == 5.0f);
  // 4 + 1 + 2*3 + 2*2 + 2*1 parameters; buffers do not count.
  CHECK(r.parameter_count() == 17);
  CHECK(r.parameters().size() == 5);
}

TEST_CASE("module registry: parameters need gradients, train/eval and zero_grad reach every child", "[nn][module]") {
  Root r;
  for (const auto& [n, t] : r.named_parameters()) CHECK(t.requires_grad());
  CHECK(r.is_training());
  r.eval();
  CHECK_FALSE(r.is_training());
  CHECK_FALSE(r.pair.is_training());
  CHECK_FALSE(r.pair.b.is_training());
  r.pair.train();  // a subtree alone
  CHECK(r.pair.a.is_training());
  CHECK_FALSE(r.is_training());

  sum(r.pair.a.w).backward();
  CHECK(r.pair.a.w.grad() == Matrix::Ones(2, 3));
  r.zero_grad();
  CHECK(r.pair.a.w.grad().isZero());
}
