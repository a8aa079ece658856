// The cosine schedule with warm-up against values worked out by hand, its config keys, and a
// training run whose loss curve follows it.
#include <catch2/catch.hpp>

#include "handretarget/data/synthetic.h"
#include "handretarget/train/config.h"
#include "handretarget/train/lr_schedule.h"
#include "handretarget/train/trainer.h"

using namespace handretarget;

TEST_CASE("cosine schedule: warm-up, then half a cosine period", "[train][schedule]") {
  // 10 epochs, 2 of warm-up, base 1e-3.
  CHECK(cosine_warmup_lr(1e-3f, 1, 10, 2) == Approx(0.5e-3));
  CHECK(cosine_warmup_lr(1e-3f, 2, 10, 2) == Approx(1e-3));
  CHECK(cosine_warmup_lr(1e-3f, 3, 10, 2) == Approx(1e-3));
  // e = 4: (1 + cos(pi / 8)) / 2 = (1 + 0.9238795) / 2 = 0.9619398.
  CHECK(cosine_warmup_lr(1e-3f, 4, 10, 2) == Approx(0.9619398e-3));
  // e = 7: (1 + cos(pi / 2)) / 2 = 0.5.
  CHECK(cosine_warmup_lr(1e-3f, 7, 10, 2) == Approx(0.5e-3));
  // e = 10, the last: (1 + cos(7 pi / 8)) / 2 = 0.0380602, small but not 0.
  CHECK(cosine_warmup_lr(1e-3f, 10, 10, 2) == Approx(0.0380602e-3));
  // No warm-up: epoch 1 trains at the base rate.
  CHECK(cosine_warmup_lr(2e-3f, 1, 5, 0) == Approx(2e-3));
}

TEST_CASE("cosine schedule: config keys and a run that follows it", "[train][schedule][e2e]") {
  CHECK(TrainConfig{}.schedule == Schedule::kPlateau);
  CHECK_THROWS_WITH(TrainConfig::from_json({{"training", {{"schedule", "step"}}}}, "c.json"),
                    Catch::Contains("schedule"));
  TrainConfig c = TrainConfig::from_json(
      {{"training", {{"schedule", "cosine"}, {"warmup_epochs", 2}, {"epochs", 5}, {"threads", 1}}},
       {"model", {{"type", "fcnn"}, {"hidden", {16, 16}}, {"between", {"batchnorm", "dropout"}}}}},
      "c.json");
  CHECK(c.schedule == Schedule::kCosine);
  CHECK(TrainConfig::from_json(c.to_json(), "again").warmup_epochs == 2);
  const Recording rec = synthesize({.fingers = 3, .rows = 600, .seed = 2});
  const TrainResult r = train_model(c, {rec}, {}, {});
  REQUIRE(r.report.history.size() == 5);
  // 5 epochs, 2 warm-up: 0.5, 1, then (1 + cos(pi t / 3)) / 2 for t = 0, 1, 2: 1, 0.75, 0.25.
  const float expected[] = {0.5e-3f, 1e-3f, 1e-3f, 0.75e-3f, 0.25e-3f};
  for (int e = 0; e < 5; ++e) CHECK(r.report.history[e].lr == Approx(expected[e]));
}
