// The FCNN itself (models/fcnn.h): its layers and names, a forward worked by hand, modes, the
// architecture record, options, and gradients through the whole network.
#include <catch2/catch.hpp>

#include <string>
#include <vector>

#include "handretarget/core/errors.h"
#include "handretarget/models/fcnn.h"
#include "nn/nn_test_util.h"

using namespace handretarget;
using namespace handretarget::test;

namespace {
ModelIo io_of(Index outputs, int context = 1) {
  ModelIo io;
  io.context = context;
  io.outputs = outputs;
  io.finger_sizes = {static_cast<int>(outputs)};
  return io;
}
}  // namespace

TEST_CASE("FCNN: the published layer stack and its parameter names", "[models][fcnn]") {
  const Fcnn f(FcnnOptions{}, io_of(42), 0);
  CHECK(names(f) == std::vector<std::string>{"fc0.weight", "fc0.bias", "bn0.weight", "bn0.bias", "fc1.weight",
                                             "fc1.bias", "fc2.weight", "fc2.bias", "fc3.weight", "fc3.bias",
                                             "bn3.weight", "bn3.bias", "out.weight", "out.bias"});
  REQUIRE(f.blocks().size() == 4);
  CHECK(f.blocks()[0].linear->weight().shape() == Shape{512, 4});
  CHECK(f.blocks()[3].linear->weight().shape() == Shape{64, 128});
  CHECK(f.output_layer().weight().shape() == Shape{42, 64});
  CHECK(f.blocks()[0].norm);
  CHECK(f.blocks()[1].drop);
  CHECK(f.blocks()[1].drop->p() == 0.3f);
  CHECK_FALSE(f.blocks()[1].norm);
  CHECK(f.kind() == "fcnn");
  CHECK(f.input_size() == 4);
  const Fcnn ctx(FcnnOptions{}, io_of(42, 3), 0);
  CHECK(ctx.blocks()[0].linear->weight().shape() == Shape{512, 12});
}

TEST_CASE("FCNN: forward of a one-hidden-layer net worked by hand", "[models][fcnn]") {
  FcnnOptions o;
  o.hidden = {2};
  o.between = {FcnnBetween::kNone};
  o.leaky_slope = 0.1f;
  Fcnn f(o, io_of(1), 0);
  f.blocks()[0].linear->weight().mutable_value() << 1, 0, 0, 0, 0, -1, 0, 0;
  f.blocks()[0].linear->bias().mutable_value() << 0.5, 0;
  f.output_layer().weight().mutable_value() << 2, 3;
  f.output_layer().bias().mutable_value() << -1;
  Matrix x(2, 4);
  x << 1, 2, 0, 0,   // h = (1.5, -2) -> leaky (1.5, -0.2) -> 3 - 0.6 - 1 = 1.4
      -1, -1, 0, 0;  // h = (-0.5, 1) -> (-0.05, 1) -> -0.1 + 3 - 1 = 1.9
  f.eval();
  const Matrix y = f.forward(Tensor(x)).value();
  CHECK(y(0, 0) == Approx(1.4f).epsilon(1e-6));
  CHECK(y(1, 0) == Approx(1.9f).epsilon(1e-6));
  CHECK_THROWS_WITH(f.forward(Tensor(Matrix::Zero(2, 5))), Catch::Contains("fcnn") && Catch::Contains("[2,5]"));
}

TEST_CASE("FCNN: eval is deterministic, training uses dropout and batch statistics", "[models][fcnn]") {
  Fcnn f(FcnnOptions{{32, 16}, {FcnnBetween::kBatchNorm, FcnnBetween::kDropout}, 0.5f, 0.01f}, io_of(5), 7);
  Rng rng(3);
  const Tensor x(random_matrix(8, 4, rng));
  f.eval();
  const Matrix a = f.forward(x).value();
  CHECK(f.forward(x).value() == a);
  f.train();
  const Matrix b = f.forward(x).value();
  CHECK(f.forward(x).value() != b);  // new dropout masks
  CHECK(b != a);
  CHECK(f.blocks()[0].norm->running_mean() != Matrix::Zero(1, 32));  // training moved the stats
  // The same seed builds the same weights; another seed does not.
  const FcnnOptions o{{32, 16}, {FcnnBetween::kBatchNorm, FcnnBetween::kDropout}, 0.5f, 0.01f};
  const Fcnn same(o, io_of(5), 7);
  const Fcnn other(o, io_of(5), 8);
  CHECK(same.output_layer().weight().value() == f.output_layer().weight().value());
  CHECK(other.output_layer().weight().value() != f.output_layer().weight().value());
}

TEST_CASE("FCNN: options are strict and the architecture record round-trips", "[models][fcnn]") {
  const FcnnOptions o = FcnnOptions::from_json(
      {{"type", "fcnn"}, {"hidden", {8, 4}}, {"between", {"none", "dropout"}}, {"dropout", 0.25}, {"leaky_slope", 0.2}},
      "model");
  CHECK(o.hidden == std::vector<Index>{8, 4});
  CHECK(o.dropout == 0.25f);
  CHECK(FcnnOptions::from_json(o.to_json(), "model").to_json() == o.to_json());
  const Fcnn f(o, io_of(3, 2), 1);
  const nlohmann::json arch = f.architecture();
  CHECK(arch["io"]["context"] == 2);
  CHECK(arch["hidden"] == nlohmann::json({8, 4}));
  CHECK_THROWS_WITH(FcnnOptions::from_json({{"hidden", {8}}, {"between", {"bn"}}}, "model"),
                    Catch::Contains("model.between") && Catch::Contains("'bn'"));
  CHECK_THROWS_WITH(FcnnOptions::from_json({{"hidden", {8, 4}}}, "model"), Catch::Contains("one entry per hidden layer"));
  CHECK_THROWS_WITH(FcnnOptions::from_json({{"hidden", nlohmann::json::array()}, {"between", nlohmann::json::array()}},
                                           "model"),
                    Catch::Contains("model.hidden"));
  CHECK_THROWS_WITH(FcnnOptions::from_json({{"dropout", 1.0}}, "model"), Catch::Contains("model.dropout"));
  CHECK_THROWS_AS(Fcnn(FcnnOptions{}, io_of(0), 0), ConfigError);
}

TEST_CASE("FCNN: between is an enum whose every value has its file name", "[models][fcnn]") {
  // Each name reads as its value, writes back as the same name and builds its layer.
  for (const auto& n : kFcnnBetweenNames) {
    INFO(n.name);
    const FcnnOptions o = FcnnOptions::from_json({{"hidden", {8}}, {"between", {n.name}}}, "model");
    REQUIRE(o.between == std::vector<FcnnBetween>{n.value});
    CHECK(o.to_json()["between"] == nlohmann::json::array({n.name}));
    const Fcnn f(o, io_of(3), 1);
    CHECK((f.blocks()[0].norm != nullptr) == (n.value == FcnnBetween::kBatchNorm));
    CHECK((f.blocks()[0].drop != nullptr) == (n.value == FcnnBetween::kDropout));
  }
  // The defaults are the published blocks, by name on disk.
  CHECK(FcnnOptions{}.to_json()["between"] == nlohmann::json({"batchnorm", "dropout", "dropout", "batchnorm"}));
  // A value without a name is refused, not written as "?" or built as no layer.
  FcnnOptions unnamed;
  unnamed.hidden = {8};
  unnamed.between = {static_cast<FcnnBetween>(7)};
  CHECK_THROWS_WITH(unnamed.to_json(), Catch::Contains("model.between") && Catch::Contains("no name"));
  CHECK_THROWS_AS(Fcnn(unnamed, io_of(3), 1), ConfigError);
  unnamed.between = {};
  CHECK_THROWS_WITH(Fcnn(unnamed, io_of(3), 1), Catch::Contains("one entry per hidden layer"));
}

TEST_CASE("FCNN: gradients through every layer (eval mode)", "[models][fcnn][grad]") {
  Fcnn f(FcnnOptions{{6, 5}, {FcnnBetween::kBatchNorm, FcnnBetween::kDropout}, 0.3f, 0.1f}, io_of(3, 2), 4);
  Rng rng(12);
  randomize(f, rng);
  f.eval();
  Tensor x(random_matrix(4, 8, rng));
  // LeakyReLU's kinks are inside the network: a step of 3e-3 keeps every pre-activation on one
  // side for these values (a larger one crosses some), as for the ReLU autoencoder.
  check_module_gradients(f, [&] { return f.forward(x); }, {{"x", x}}, {.h = 3e-3, .skip = {}});
}
