// Input augmentation (training.augment): off leaves batches alone; gain and offset are one draw
// per glove input and batch, shared by a window's frames; noise has the asked spread; the
// result stays in [0, 1]; seeded; config keys and their ranges; the trainer applies it.
#include <catch2/catch.hpp>

#include <cmath>

#include "handretarget/core/errors.h"
#include "handretarget/data/synthetic.h"
#include "handretarget/train/augment.h"
#include "handretarget/train/config.h"
#include "handretarget/train/trainer.h"
#include "train/small_fcnn_config.h"

using namespace handretarget;

namespace {
// rows x (4 * frames) inputs strictly inside (0.2, 0.8), so small gains and offsets do not clip.
Matrix inputs(Index rows, int frames) {
  Matrix x(rows, 4 * frames);
  for (Index i = 0; i < x.rows(); ++i) {
    for (Index c = 0; c < x.cols(); ++c) x(i, c) = 0.25f + 0.5f * float((i * 7 + c * 3) % 11) / 11.0f;
  }
  return x;
}
}  // namespace

TEST_CASE("augment: all zero is off and returns the batch unchanged", "[train][augment]") {
  InputAugmenter a({}, 4, 1);
  const Matrix x = inputs(5, 1);
  CHECK(a.apply(x) == x);
}

TEST_CASE("augment: gain and offset are one affine map per input and batch, the same for every frame",
          "[train][augment]") {
  InputAugmenter a({.noise = 0.0, .gain = 0.2, .offset = 0.05}, 4, 7);
  const Matrix x = inputs(30, 2);  // two frames: columns k and k + 4 are the same glove input
  const Matrix y = a.apply(x);
  for (int k = 0; k < 4; ++k) {
    // Recover g and o from two rows, then every value of that input in both frames must follow.
    const double g = (y(1, k) - y(0, k)) / (x(1, k) - x(0, k));
    const double o = y(0, k) - g * x(0, k);
    CHECK(g >= 0.8 - 1e-6);
    CHECK(g <= 1.2 + 1e-6);
    CHECK(std::abs(o) <= 0.05 + 1e-6);
    for (Index i = 0; i < x.rows(); ++i) {
      CHECK(y(i, k) == Approx(g * x(i, k) + o).margin(1e-5));
      CHECK(y(i, k + 4) == Approx(g * x(i, k + 4) + o).margin(1e-5));
    }
  }
  // The next batch draws again.
  const Matrix z = a.apply(x);
  CHECK(z != y);
}

TEST_CASE("augment: the noise has the asked standard deviation and the result stays within 0..1",
          "[train][augment]") {
  InputAugmenter a({.noise = 0.01, .gain = 0.0, .offset = 0.0}, 4, 3);
  const Matrix x = Matrix::Constant(5000, 4, 0.5f);
  const Matrix y = a.apply(x);
  const double mean = double(y.sum()) / double(y.size());
  const double var = double((y.array() - float(mean)).square().sum()) / double(y.size() - 1);
  CHECK(mean == Approx(0.5).margin(3e-4));  // 20000 values: the mean's sd is 7e-5
  CHECK(std::sqrt(var) == Approx(0.01).epsilon(0.03));
  // At the ends of the glove's range the clip holds: 1.0 with a positive offset stays 1.0.
  InputAugmenter edge({.noise = 0.05, .gain = 0.3, .offset = 0.3}, 4, 4);
  Matrix ends(100, 4);
  for (Index i = 0; i < ends.rows(); ++i) ends.row(i).setConstant(i % 2 == 0 ? 0.0f : 1.0f);
  const Matrix e = edge.apply(ends);
  CHECK(e.minCoeff() >= 0.0f);
  CHECK(e.maxCoeff() <= 1.0f);
  CHECK((e.array() == 1.0f).any());
  CHECK((e.array() == 0.0f).any());
}

TEST_CASE("augment: seeded, and a batch that is not whole frames is a ShapeError", "[train][augment]") {
  const AugmentOptions o{.noise = 0.02, .gain = 0.1, .offset = 0.02};
  const Matrix x = inputs(10, 1);
  InputAugmenter a(o, 4, 11), b(o, 4, 11), c(o, 4, 12);
  CHECK(a.apply(x) == b.apply(x));
  CHECK(a.apply(x) != c.apply(x));
  CHECK_THROWS_AS(a.apply(Matrix::Constant(2, 5, 0.5f)), ShapeError);
}

TEST_CASE("augment: config keys, defaults off, ranges named", "[train][augment][config]") {
  const TrainConfig d;
  CHECK_FALSE(d.augment.enabled());
  const TrainConfig c = TrainConfig::from_json(
      {{"training", {{"augment", {{"noise", 0.01}, {"gain", 0.05}, {"offset", 0.02}}}}}}, "c.json");
  CHECK(c.augment.noise == 0.01);
  CHECK(c.augment.gain == 0.05);
  CHECK(c.augment.offset == 0.02);
  const TrainConfig back = TrainConfig::from_json(c.to_json(), "again");
  CHECK(back.augment.offset == 0.02);
  CHECK_THROWS_WITH(TrainConfig::from_json({{"training", {{"augment", {{"noise", 0.6}}}}}}, "c.json"),
                    Catch::Contains("noise"));
  CHECK_THROWS_WITH(TrainConfig::from_json({{"training", {{"augment", {{"scale", 0.1}}}}}}, "c.json"),
                    Catch::Contains("scale"));
}

TEST_CASE("augment: a training run with it differs from one without and repeats exactly", "[train][augment][e2e]") {
  const Recording rec = synthesize({.fingers = 3, .rows = 600, .seed = 4});
  TrainConfig c = test::small_fcnn_config(2, 16);
  const TrainResult plain = train_model(c, {rec}, {}, {});
  c.augment = {.noise = 0.01, .gain = 0.05, .offset = 0.02};
  const TrainResult a = train_model(c, {rec}, {}, {});
  const TrainResult b = train_model(c, {rec}, {}, {});
  const Eigen::MatrixXd x = rec.inputs.topRows(20);
  CHECK(a.model.predict_outputs(x) != plain.model.predict_outputs(x));
  CHECK(a.model.predict_outputs(x) == b.model.predict_outputs(x));
  CHECK(a.model.training["config"]["training"]["augment"]["gain"] == 0.05);
}
