// Sequential (nn/sequential.h): its forward and plan walk the children in order, the specs count
// what they build without building it, and a spec draws its weights when built, in order.
#include <catch2/catch.hpp>

#include <algorithm>
#include <string>
#include <typeinfo>
#include <vector>

#include "handretarget/core/inference_plan.h"
#include "handretarget/core/ops/activation.h"
#include "handretarget/core/ops/matmul.h"
#include "handretarget/nn/batch_norm.h"
#include "handretarget/nn/dropout.h"
#include "handretarget/nn/layer_norm.h"
#include "handretarget/nn/linear.h"
#include "handretarget/nn/sequential.h"
#include "nn/nn_test_util.h"

using namespace handretarget;
using namespace handretarget::test;

namespace {

std::vector<LayerSpec> stack(Rng& rng) {
  return {Linear::spec("fc0", {5, 7, true, LinearActivation::kGelu}, rng), BatchNorm1d::spec("bn0", {7}),
          Dropout::spec("drop0", {0.25f, 9}), Linear::spec("fc1", {7, 4, true, LinearActivation::kLeakyRelu, 0.2f}, rng),
          LayerNorm::spec("norm", {4}), Linear::spec("out", {4, 3, false}, rng, ModuleRole::kHead)};
}

}  // namespace

TEST_CASE("Sequential: children in order under their names and roles, counted before they are built",
          "[nn][sequential]") {
  Rng counting(1);
  const std::vector<LayerSpec> specs = stack(counting);
  // 5*7+7, 2*7, 0, 7*4+4, 2*4, 4*3: worked out by hand.
  CHECK(parameter_count(specs) == 42.0 + 14 + 32 + 8 + 12);
  // Counting drew nothing: the generator is where it started.
  Rng fresh(1);
  CHECK(counting.next_u64() == fresh.next_u64());

  Rng rng(3);
  Sequential s(stack(rng));
  CHECK(double(s.parameter_count()) == parameter_count(stack(counting)));
  CHECK(names(s) == std::vector<std::string>{"fc0.weight", "fc0.bias", "bn0.weight", "bn0.bias", "fc1.weight",
                                             "fc1.bias", "norm.weight", "norm.bias", "out.weight"});
  std::vector<std::string> heads;
  for (const auto& [n, t] : s.named_head_parameters()) heads.push_back(n);
  CHECK(heads == std::vector<std::string>{"out.weight"});
  REQUIRE(s.size() == 6);
  CHECK(s.name_at(2) == "drop0");
  // Built in order from one generator: the same weights as the layers made one after another.
  Rng again(3);
  const Linear fc0(LinearOptions{5, 7, true}, again);
  const Linear fc1(LinearOptions{7, 4, true}, again);
  CHECK(s.get<Linear>(0).weight().value() == fc0.weight().value());
  CHECK(s.get<Linear>(3).weight().value() == fc1.weight().value());
  CHECK_THROWS_AS(s.get<Linear>(1), std::bad_cast);
}

TEST_CASE("Sequential: forward is the children's forwards composed, the plan matches it", "[nn][sequential]") {
  Rng rng(5);
  Sequential s(stack(rng));
  randomize(s, rng);
  const Matrix x = random_matrix(6, 5, rng, -1.0, 1.0);
  s.eval();
  const auto& fc0 = s.get<Linear>(0);
  const auto& fc1 = s.get<Linear>(3);
  const auto& out = s.get<Linear>(5);
  // By hand, op by op: GELU after fc0 and the fused LeakyReLU after fc1 are the layers' activations.
  Tensor h = gelu(linear(Tensor(x), fc0.weight(), fc0.bias()));
  h = const_cast<BatchNorm1d&>(s.get<BatchNorm1d>(1)).forward(h);
  h = linear_leaky_relu(h, fc1.weight(), fc1.bias(), 0.2f);
  h = const_cast<LayerNorm&>(s.get<LayerNorm>(4)).forward(h);
  h = linear(h, out.weight(), Tensor());
  const Matrix y = s.forward(Tensor(x)).value();
  CHECK(y == h.value());

  for (Index r = 0; r < x.rows(); ++r) {
    PlanBuilder b(5);
    const auto plan = b.finish(s.lower_plan(b, b.input()));
    Matrix row(1, 3);
    const Matrix in = x.row(r);
    plan->run(in.data(), row.data(), *plan->make_workspace());
    CHECK((row - y.row(r)).cwiseAbs().maxCoeff() <= 1e-5f * std::max(1.0f, y.row(r).cwiseAbs().maxCoeff()));
  }
}
