// The weight average (training.ema_decay): the update rule against values worked out by hand,
// apply/restore, the epoch loop's step hook, and a training run whose written model is the
// average (it round-trips through the model file, and its figures are the file's).
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <vector>

#include "handretarget/core/errors.h"
#include "handretarget/core/ops/elementwise.h"
#include "handretarget/core/ops/reduce.h"
#include "handretarget/data/synthetic.h"
#include "handretarget/nn/linear.h"
#include "handretarget/train/epoch_loop.h"
#include "handretarget/train/trainer.h"
#include "handretarget/train/weight_average.h"
#include "train/small_fcnn_config.h"

using namespace handretarget;
namespace fs = std::filesystem;

namespace {

// A 1 -> 1 linear layer whose weight and bias the test sets.
struct OneWeight {
  Rng rng{0};
  Linear layer{{1, 1, true}, rng};
  void set(float w, float b) {
    layer.weight().mutable_value()(0, 0) = w;
    layer.bias().mutable_value()(0, 0) = b;
  }
  float w() const { return layer.weight().value()(0, 0); }
  float b() const { return layer.bias().value()(0, 0); }
};

}  // namespace

TEST_CASE("ema: the decay ramps as (1 + t) / (10 + t) up to the configured value", "[train][ema]") {
  CHECK(WeightEma::decay_at(0.999, 1) == Approx(2.0 / 11.0));
  CHECK(WeightEma::decay_at(0.999, 100) == Approx(101.0 / 110.0));
  // (1 + t) / (10 + t) passes 0.999 at t = 8991.
  CHECK(WeightEma::decay_at(0.999, 9000) == Approx(0.999));
  CHECK(WeightEma::decay_at(0.5, 8) == Approx(0.5));  // 9 / 18
  CHECK(WeightEma::decay_at(0.5, 7) == Approx(8.0 / 17.0));
}

TEST_CASE("ema: updates against values worked out by hand, apply and restore", "[train][ema]") {
  OneWeight m;
  m.set(1.0f, -2.0f);
  WeightEma ema(m.layer, 0.5);
  // t = 1: d = min(0.5, 2/11) = 2/11. avg_w = 2/11 * 1 + 9/11 * 3 = 29/11; avg_b = 2/11 * -2 + 9/11 * 0.
  m.set(3.0f, 0.0f);
  ema.update();
  // t = 2: d = min(0.5, 3/12) = 1/4. avg_w = 1/4 * 29/11 + 3/4 * 5 = 194/44; avg_b = 1/4 * -4/11 + 3/4 * 1.
  m.set(5.0f, 1.0f);
  ema.update();
  CHECK(ema.updates() == 2);
  REQUIRE(ema.average().size() == 2);  // weight, bias
  m.layer.eval();
  ema.apply();
  CHECK(ema.applied());
  CHECK(m.w() == Approx(194.0 / 44.0).epsilon(1e-6));  // 4.409091
  CHECK(m.b() == Approx(-1.0 / 11.0 + 0.75).epsilon(1e-6));  // 0.659091
  // The averaged weights are what a forward pass uses: 4.409091 * 2 + 0.659091.
  const Tensor y = m.layer.forward(Tensor(Matrix::Constant(1, 1, 2.0f)));
  CHECK(y.value()(0, 0) == Approx(2 * 194.0 / 44.0 - 1.0 / 11.0 + 0.75).epsilon(1e-6));
  CHECK_THROWS_AS(ema.apply(), TrainingError);
  CHECK_THROWS_AS(ema.update(), TrainingError);
  ema.restore();
  CHECK_FALSE(ema.applied());
  CHECK(m.w() == 5.0f);
  CHECK(m.b() == 1.0f);
}

TEST_CASE("ema: a decay outside (0, 1) is a ConfigError naming the option", "[train][ema]") {
  OneWeight m;
  CHECK_THROWS_WITH(WeightEma(m.layer, 1.0), Catch::Contains("training.ema_decay"));
  CHECK_THROWS_AS(WeightEma(m.layer, 0.0), ConfigError);
  const nlohmann::json bad = {{"training", {{"ema_decay", 1.0}}}};
  CHECK_THROWS_WITH(TrainConfig::from_json(bad, "c.json"), Catch::Contains("ema_decay"));
  const TrainConfig c = TrainConfig::from_json({{"training", {{"ema_decay", 0.99}}}}, "c.json");
  CHECK(c.ema_decay == 0.99);
  CHECK(TrainConfig::from_json(c.to_json(), "again").ema_decay == 0.99);
  CHECK(TrainConfig{}.ema_decay == 0.0);  // off unless asked
}

TEST_CASE("ema: the epoch loop calls after_step once per optimiser step", "[train][ema][epoch_loop]") {
  OneWeight m;
  Adam adam(m.layer.parameters(), {0.01f, 0.9f, 0.999f, 1e-8f, 0.0f});
  Matrix x(7, 1), y(7, 1);
  for (Index i = 0; i < 7; ++i) {
    x(i, 0) = 0.1f * float(i);
    y(i, 0) = 3.0f * x(i, 0);
  }
  int calls = 0;
  EpochLoopOptions o{.epochs = 3, .batch_size = 3, .min_batch = 2, .shuffle_seed = 1};
  o.after_step = [&] { ++calls; };
  run_epoch_loop(
      m.layer, adam, x, y, [&](const Tensor& a, const Tensor& b) { return mse(m.layer.forward(a), b); },
      [](double t) { return t; }, o, {});
  // 7 rows in batches of 3: 3, 3 and a last row below min_batch that waits: 2 steps an epoch.
  CHECK(calls == 6);
  CHECK(adam.steps() == 6);
}

TEST_CASE("ema: training writes the averaged weights, the same file reloads, its figures are the file's",
          "[train][ema][e2e]") {
  const Recording train = synthesize({.fingers = 3, .rows = 1500, .seed = 5});
  const Recording test = synthesize({.fingers = 3, .rows = 400, .seed = 6});
  TrainConfig c = test::small_fcnn_config(4, 32);
  const std::string path = (fs::temp_directory_path() / "hr_ema_test.hrm").string();
  fs::remove(path);
  TrainOptions opts;
  opts.out_path = path;
  const TrainResult plain = train_model(c, {train}, {test}, {});
  c.ema_decay = 0.9;
  const TrainResult ema = train_model(c, {train}, {test}, opts);

  // The raw training is the same run (the average does not feed back), so the difference in the
  // written weights is the average's.
  const Eigen::MatrixXd x = test.inputs.topRows(20);
  CHECK(plain.model.predict_outputs(x) != ema.model.predict_outputs(x));
  const TrainedModel back = load_trained_model(path);
  CHECK(back.predict_outputs(x) == ema.model.predict_outputs(x));
  CHECK(back.training["config"]["training"]["ema_decay"] == 0.9);
  // The run's test figures were measured on the weights the file holds.
  const nlohmann::json again = evaluate_model(back, {test});
  CHECK(again["mae_deg"].get<double>() == Approx(ema.metrics["mae_deg"].get<double>()).epsilon(1e-9));
  CHECK(again["geod_deg"].get<double>() == Approx(ema.metrics["geod_deg"].get<double>()).epsilon(1e-9));
  // Seeded: the same config reproduces the run, average included.
  const TrainResult twice = train_model(c, {train}, {test}, {});
  CHECK(twice.model.predict_outputs(x) == ema.model.predict_outputs(x));
  fs::remove(path);
}
