// What keeps fine-tuning from hurting the rest of a session (train/finetune_safety.h): the
// spread glove inputs, the rehearsal rows in every batch, the L2-SP gradient, the guard, and the
// time-block validation split (data/split.h SplitMode::kBlocks).
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "handretarget/core/errors.h"
#include "handretarget/data/dataset.h"
#include "handretarget/data/split.h"
#include "handretarget/data/synthetic.h"
#include "handretarget/train/config.h"
#include "handretarget/train/finetune.h"
#include "handretarget/train/finetune_safety.h"
#include "handretarget/train/trainer.h"

using namespace handretarget;

namespace {

Recording synth3(long rows, std::uint64_t seed) {
  SynthOptions so;
  so.fingers = 3;
  so.rows = rows;
  so.seed = seed;
  so.outlier_fraction = 0.0;
  return synthesize(so);
}

TrainedModel small_base(const Recording& rec) {
  const nlohmann::json cfg = {
      {"model", {{"type", "fcnn"}, {"hidden", {48, 24}}, {"between", {"batchnorm", "none"}}}},
      {"data", {{"filter", false}}},
      {"training", {{"epochs", 6}, {"batch_size", 64}, {"seed", 1}}}};
  return train_model(TrainConfig::from_json(cfg, "finetune-safety-test"), {rec}, {}, TrainOptions{}).model;
}

TrainedModel copy_of(const TrainedModel& m) { return parse_trained_model(serialize_trained_model(m), "base.hrm"); }

}  // namespace

TEST_CASE("spread glove inputs: within 0..1, one still frame repeated over the context, seeded", "[train][finetune]") {
  const Eigen::MatrixXd x = spread_glove_inputs(500, 4, 3, 9);
  REQUIRE(x.rows() == 500);
  REQUIRE(x.cols() == 12);
  CHECK(x.minCoeff() >= 0.0);
  CHECK(x.maxCoeff() < 1.0);
  // Spread: every input reaches both ends of the range.
  for (int k = 0; k < 4; ++k) {
    CHECK(x.col(k).minCoeff() < 0.02);
    CHECK(x.col(k).maxCoeff() > 0.98);
  }
  for (int t = 1; t < 3; ++t) CHECK(x.middleCols(4 * t, 4) == x.leftCols(4));
  CHECK(spread_glove_inputs(500, 4, 3, 9) == x);
  CHECK(spread_glove_inputs(500, 4, 3, 10) != x);
  CHECK_THROWS_AS(spread_glove_inputs(0, 4, 1, 0), ConfigError);
}

TEST_CASE("rehearsal: every batch keeps its rows and gets ceil(b * ratio) pool rows after them", "[train][finetune]") {
  // Pool row i: inputs (i, -i), target 1000 + i, so an appended pair is recognisably one pool row.
  Matrix px(10, 2), py(10, 1);
  for (int i = 0; i < 10; ++i) {
    px(i, 0) = static_cast<float>(i);
    px(i, 1) = static_cast<float>(-i);
    py(i, 0) = 1000.0f + static_cast<float>(i);
  }
  RehearsalMix mix(px, py, 0.5, 3);
  CHECK(mix.rows_for(64) == 32);
  CHECK(mix.rows_for(7) == 4);
  std::set<int> seen;
  for (int batch = 0; batch < 20; ++batch) {
    Matrix x = Matrix::Constant(7, 2, 0.5f), y = Matrix::Constant(7, 1, -1.0f);
    mix.extend(x, y);
    REQUIRE(x.rows() == 11);
    REQUIRE(y.rows() == 11);
    CHECK(x.topRows(7) == Matrix::Constant(7, 2, 0.5f));
    CHECK(y.topRows(7) == Matrix::Constant(7, 1, -1.0f));
    for (int r = 7; r < 11; ++r) {
      const int i = static_cast<int>(x(r, 0));
      REQUIRE(i >= 0);
      REQUIRE(i < 10);
      CHECK(x(r, 1) == static_cast<float>(-i));
      CHECK(y(r, 0) == 1000.0f + static_cast<float>(i));
      seen.insert(i);
    }
  }
  CHECK(seen.size() == 10);  // 80 draws with replacement reach every one of 10 rows
  RehearsalMix none(px, py, 0.0, 3);
  Matrix x = Matrix::Zero(5, 2), y = Matrix::Zero(5, 1);
  none.extend(x, y);
  CHECK(x.rows() == 5);
  Matrix wrong = Matrix::Zero(5, 3);
  CHECK_THROWS_AS(mix.extend(wrong, y), ShapeError);
  CHECK_THROWS_AS(RehearsalMix(Matrix(0, 2), Matrix(0, 1), 0.5, 0), ConfigError);
  CHECK_THROWS_AS(RehearsalMix(px, Matrix::Zero(9, 1), 0.5, 0), ConfigError);
}

TEST_CASE("L2-SP: value alpha ||w - w0||^2 and its gradient match finite differences", "[train][finetune]") {
  Rng rng(5);
  Matrix a0(3, 4), b0(1, 4);
  for (Index i = 0; i < a0.size(); ++i) a0.data()[i] = static_cast<float>(rng.normal());
  for (Index i = 0; i < b0.size(); ++i) b0.data()[i] = static_cast<float>(rng.normal());
  Tensor a(a0, true), b(b0, true);
  const double alpha = 0.3;
  const L2SpPenalty pen({a, b}, alpha);
  CHECK(pen.value() == 0.0);
  // Move the weights, then compare the added gradient with central differences of value().
  for (Index i = 0; i < a0.size(); ++i) a.mutable_value().data()[i] += static_cast<float>(0.5 * rng.normal());
  b.mutable_value()(0, 2) += 1.0f;
  const double expected = alpha * (static_cast<double>((a.value() - a0).squaredNorm()) + 1.0);
  CHECK(pen.value() == Approx(expected).epsilon(1e-5));
  a.zero_grad();
  b.zero_grad();
  pen.add_gradient();
  for (Tensor* t : {&a, &b}) {
    for (Index i = 0; i < t->value().size(); ++i) {
      const float h = 1e-2f;
      float& w = t->mutable_value().data()[i];
      const float keep = w;
      w = keep + h;
      const double up = pen.value();
      w = keep - h;
      const double down = pen.value();
      w = keep;
      CHECK(t->grad().data()[i] == Approx((up - down) / (2.0 * h)).epsilon(1e-3).margin(1e-4));
    }
  }
  CHECK(b.grad()(0, 2) == Approx(2.0 * alpha * 1.0));
  CHECK_THROWS_AS(L2SpPenalty({a}, -1.0), ConfigError);
}

TEST_CASE("the guard: the base bit for bit unless a blend is clearly better, a blend set exactly", "[train][finetune]") {
  Matrix s0 = Matrix::Constant(2, 2, 1.0f);
  const std::vector<Matrix> base = {Matrix::Constant(2, 2, 1.0f)};
  const std::vector<Matrix> tuned = {Matrix::Constant(2, 2, 3.0f)};
  std::vector<Matrix*> slots = {&s0};
  // A loss whose minimum is the midpoint (value 2): 0.5 wins among 0.25, 0.5, 1.
  const auto loss = [&] { return 1.0 + static_cast<double>((s0.array() - 2.0f).square().sum()); };
  const double base_loss = 5.0;  // loss() at the base values
  GuardChoice g = guard_blend(slots, base, tuned, {0.25, 0.5, 1.0}, 0.1, base_loss, loss);
  CHECK(g.weight == 0.5);
  CHECK(g.loss == 1.0);
  CHECK(g.losses == std::vector<double>{2.0, 1.0, 5.0});
  CHECK(s0 == Matrix::Constant(2, 2, 2.0f));
  // Tuned weights no better than the base: the base comes back exactly.
  g = guard_blend(slots, base, tuned, {1.0}, 0.0, base_loss, loss);
  CHECK(g.weight == 0.0);
  CHECK(g.loss == base_loss);
  CHECK(s0 == base[0]);
  // Better, but not by the minimum gain: still the base.
  g = guard_blend(slots, base, tuned, {0.25}, 0.7, base_loss, loss);  // 2 > 0.3 * 5
  CHECK(g.weight == 0.0);
  CHECK(s0 == base[0]);
  g = guard_blend(slots, base, tuned, {0.25}, 0.5, base_loss, loss);  // 2 < 0.5 * 5
  CHECK(g.weight == 0.25);
  CHECK(s0 == Matrix::Constant(2, 2, 1.5f));
  g = guard_blend(slots, base, tuned, {1.0}, 0.0, 100.0, loss);
  CHECK(s0 == tuned[0]);
  CHECK_THROWS_AS(guard_blend(slots, base, tuned, {0.0}, 0.0, base_loss, loss), ConfigError);
  CHECK_THROWS_AS(guard_blend(slots, base, tuned, {1.0}, 1.0, base_loss, loss), ConfigError);
}

TEST_CASE("the time-block split: one block of block_rows in every five at 0.2, per recording", "[data][split]") {
  const Recording r1 = synth3(1000, 1), r2 = synth3(130, 2);
  const Dataset d = make_windows({r1, r2}, 1);
  std::vector<long> rows(static_cast<std::size_t>(d.size()));
  for (long i = 0; i < d.size(); ++i) rows[static_cast<std::size_t>(i)] = i;
  const Split s = split_rows(d, rows, {.mode = SplitMode::kBlocks, .test_fraction = 0.2, .val_fraction = 0.0,
                                       .block_rows = 40});
  // Recording 1: blocks 4, 9, 14, 19, 24 (rows 160-199, 360-399, ...); recording 2 (130 rows,
  // blocks 0-3): none.
  std::vector<long> expected;
  for (long b : {4L, 9L, 14L, 19L, 24L}) {
    for (long i = 40 * b; i < 40 * b + 40; ++i) expected.push_back(i);
  }
  CHECK(s.test == expected);
  CHECK(s.train.size() == 1130 - 200);
  CHECK(s.val.empty());
  CHECK_THROWS_AS(split_rows(d, rows, {.mode = SplitMode::kBlocks, .test_fraction = 0.2, .val_fraction = 0.1}),
                  ConfigError);
  CHECK_THROWS_AS(split_rows(d, rows, {.mode = SplitMode::kBlocks, .test_fraction = 0.2, .val_fraction = 0.0,
                                       .block_rows = 0}),
                  ConfigError);
}

namespace {

// Another user: the same hand motions, a glove that reads a compressed, offset range.
Recording other_user(long rows, std::uint64_t seed) {
  Recording r = synth3(rows, seed);
  r.inputs = (0.6 * r.inputs.array() + 0.3).matrix();
  return r;
}

std::vector<Matrix> state_of(TrainedModel& m) {
  std::vector<Matrix> s;
  for (auto& [name, value] : m.model->named_state()) s.push_back(*value);
  return s;
}

std::vector<Matrix> weights_of(const TrainedModel& m) {
  std::vector<Matrix> s;
  for (const auto& [name, t] : m.model->named_parameters()) s.push_back(t.value());
  return s;
}

double distance(const std::vector<Matrix>& a, const std::vector<Matrix>& b) {
  double d = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) d += static_cast<double>((a[i] - b[i]).squaredNorm());
  return std::sqrt(d);
}

FinetuneOptions plain_options() {
  FinetuneOptions o;
  o.epochs = 6;
  o.lr = 1e-3;
  o.rehearsal = 0.0;
  o.l2sp = 0.0;
  o.min_gain = 0.0;
  o.blend_weights = {1.0};
  return o;
}

}  // namespace

TEST_CASE("finetune's guard returns the base bit for bit when tuning gains less than the minimum gain", "[train][finetune]") {
  TrainedModel base = small_base(synth3(1500, 4));
  const std::vector<Matrix> base_state = state_of(base);
  FinetuneOptions o = plain_options();
  o.epochs = 1;
  o.lr = 1e-7;  // the weights barely move (the BatchNorm statistics follow the new rows)
  FinetuneResult moved = finetune_model(copy_of(base), {other_user(800, 12)}, o);
  REQUIRE(moved.report.blend_weight == 1.0);  // min gain 0: any gain is taken
  CHECK(distance(state_of(moved.model), base_state) > 0.0);
  // The gain is less than half the base's loss, so a minimum gain of 0.5 keeps the base.
  REQUIRE(moved.report.best_validation_loss > 0.5 * moved.report.base_validation_loss);
  o.min_gain = 0.5;
  FinetuneResult kept = finetune_model(copy_of(base), {other_user(800, 12)}, o);
  CHECK(kept.report.blend_weight == 0.0);
  CHECK(kept.report.best_epoch == 0);
  CHECK(kept.report.best_validation_loss == kept.report.base_validation_loss);
  const std::vector<Matrix> s = state_of(kept.model);
  for (std::size_t i = 0; i < s.size(); ++i) CHECK(s[i] == base_state[i]);
}

TEST_CASE("finetune's rehearsal and L2-SP keep the model nearer the base", "[train][finetune]") {
  TrainedModel base = small_base(synth3(1500, 4));
  const std::vector<Matrix> base_weights = weights_of(base);
  const Eigen::MatrixXd spread = spread_glove_inputs(2000, 4, 1, 77);
  const Eigen::MatrixXd base_pred = base.predict_angles(spread);
  const Recording fresh = other_user(1000, 12);
  FinetuneOptions o = plain_options();
  FinetuneResult plain = finetune_model(copy_of(base), {fresh}, o);
  REQUIRE(plain.report.blend_weight == 1.0);
  o.rehearsal = 1.0;
  o.distill_rows = 4096;
  o.base_data = {synth3(300, 5)};
  o.base_data_paths = {"base-rows.csv"};
  FinetuneResult rehearsed = finetune_model(copy_of(base), {fresh}, o);
  CHECK(rehearsed.report.rehearsal_pool_rows == 4096 + 300);
  // Away from the new data, the rehearsed model predicts nearer the base than the plain one.
  const auto drift = [&](const TrainedModel& m) { return (m.predict_angles(spread) - base_pred).cwiseAbs().mean(); };
  CHECK(drift(rehearsed.model) < 0.8 * drift(plain.model));
  o = plain_options();
  o.l2sp = 10.0;
  FinetuneResult held = finetune_model(copy_of(base), {fresh}, o);
  CHECK(distance(weights_of(held.model), base_weights) < 0.8 * distance(weights_of(plain.model), base_weights));
}
