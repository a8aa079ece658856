// The epoch loop on a one-layer model: batches, observers in order, the best epoch's weights
// restored, early stopping, the plateau schedule, non-finite losses.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "handretarget/core/errors.h"
#include "handretarget/core/ops/elementwise.h"
#include "handretarget/core/ops/reduce.h"
#include "handretarget/nn/linear.h"
#include "handretarget/train/epoch_loop.h"

using namespace handretarget;

namespace {

// y = 2 x0 - x1 on 8 rows.
struct Problem {
  Matrix x{8, 2};
  Matrix y{8, 1};
  Problem() {
    for (Index i = 0; i < 8; ++i) {
      x(i, 0) = 0.1f * float(i);
      x(i, 1) = 1.0f - 0.05f * float(i * i % 5);
      y(i, 0) = 2 * x(i, 0) - x(i, 1);
    }
  }
};

// Records each epoch and the layer's weight at that moment.
struct Recorder : EpochObserver {
  explicit Recorder(const Linear& l, std::vector<std::string>* order = nullptr, std::string name = "")
      : layer(l), order(order), name(std::move(name)) {}
  void on_epoch_end(const EpochRecord& r, int total) override {
    records.push_back(r);
    weights.push_back(layer.weight().value());
    totals.push_back(total);
    if (order) order->push_back(name + std::to_string(r.epoch));
  }
  const Linear& layer;
  std::vector<std::string>* order;
  std::string name;
  std::vector<EpochRecord> records;
  std::vector<Matrix> weights;
  std::vector<int> totals;
};

// A fresh one-layer model and its optimiser on the problem.
struct Setup {
  explicit Setup(float lr = 0.05f) : adam(layer.parameters(), {lr, 0.9f, 0.999f, 1e-8f, 0.0f}) {}
  Problem p;
  Rng rng{1};
  Linear layer{{2, 1, true}, rng};
  Adam adam;
  BatchLoss mse_loss() {
    return [this](const Tensor& x, const Tensor& y) { return mse(layer.forward(x), y); };
  }
};

// The selection losses an epoch sees, scripted.
SelectionLoss script(std::vector<double> values) {
  return [values, i = std::size_t{0}](double) mutable { return values.at(i++); };
}

}  // namespace

TEST_CASE("epoch loop: batches, observers in order, best weights restored", "[train][epoch_loop]") {
  Setup st;
  const Problem& p = st.p;
  Linear& layer = st.layer;
  Adam& adam = st.adam;
  int batches = 0;
  std::vector<Index> sizes;
  const BatchLoss loss = [&](const Tensor& x, const Tensor& y) {
    ++batches;
    sizes.push_back(x.rows());
    return mse(layer.forward(x), y);
  };
  std::vector<std::string> order;
  Recorder first(layer, &order, "a"), second(layer, &order, "b");
  // 8 rows in batches of 3: 3, 3, and a last batch of 2 (>= min_batch 2) trains too.
  const EpochLoopResult r = run_epoch_loop(layer, adam, p.x, p.y, loss, script({3.0, 2.0, 2.5, 1.0, 1.5}),
                                           {.epochs = 5, .batch_size = 3, .min_batch = 2, .shuffle_seed = 9},
                                           {&first, &second});
  CHECK(batches == 15);
  CHECK(sizes == std::vector<Index>{3, 3, 2, 3, 3, 2, 3, 3, 2, 3, 3, 2, 3, 3, 2});
  CHECK(order == std::vector<std::string>{"a1", "b1", "a2", "b2", "a3", "b3", "a4", "b4", "a5", "b5"});
  CHECK(first.totals == std::vector<int>(5, 5));
  CHECK(r.epochs_run == 5);
  CHECK(r.best_epoch == 4);
  CHECK(r.best_loss == 1.0);
  CHECK(r.timed_epochs == 4);
  std::vector<bool> improved;
  for (const auto& rec : first.records) improved.push_back(rec.improved);
  CHECK(improved == std::vector<bool>{true, true, false, true, false});
  CHECK(first.records[2].val_loss == 2.5);
  CHECK(first.records.back().lr == 0.05f);
  // The weights after training are those of epoch 4, not 5, and the layer is in eval mode.
  CHECK(layer.weight().value() == first.weights[3]);
  CHECK(first.weights[4] != first.weights[3]);
  CHECK_FALSE(layer.is_training());
  // Every epoch reports its mean training loss.
  for (const auto& rec : first.records) CHECK(std::isfinite(rec.train_loss));
}

TEST_CASE("epoch loop: a last batch below min_batch waits, the shuffle is seeded", "[train][epoch_loop]") {
  const auto run = [&](Index min_batch, std::uint64_t seed, int* batches) {
    Setup st;
    const Problem& p = st.p;
    Linear& layer = st.layer;
    Adam& adam = st.adam;
    const BatchLoss loss = [&](const Tensor& x, const Tensor& y) {
      ++*batches;
      return mse(layer.forward(x), y);
    };
    run_epoch_loop(layer, adam, p.x, p.y, loss, [](double t) { return t; },
                   {.epochs = 2, .batch_size = 7, .min_batch = min_batch, .shuffle_seed = seed}, {});
    return Matrix(layer.weight().value());
  };
  int two = 0, one = 0, again = 0, other = 0;
  const Matrix a = run(2, 3, &two);
  CHECK(two == 2);  // 7 + (1 row waits) per epoch
  run(1, 3, &one);
  CHECK(one == 4);  // 7 + 1 per epoch
  CHECK(run(2, 3, &again) == a);
  CHECK(run(2, 4, &other) != a);
}

TEST_CASE("epoch loop: early stop after patience epochs without improvement", "[train][epoch_loop]") {
  Setup st;
  const Problem& p = st.p;
  Linear& layer = st.layer;
  Adam& adam = st.adam;
  Recorder rec(layer);
  EarlyStopObserver stop(2);
  HistoryObserver history;
  // Improves at 1, 2; epochs 3 and 4 do not: stops after epoch 4 of 10.
  const EpochLoopResult r = run_epoch_loop(
      layer, adam, p.x, p.y, st.mse_loss(),
      script({5, 4, 4.5, 4.0, 1, 1, 1, 1, 1, 1}), {.epochs = 10, .batch_size = 4, .min_batch = 2, .shuffle_seed = 0},
      {&rec, &stop, &history});
  CHECK(r.epochs_run == 4);
  CHECK(history.history().size() == 4);
  CHECK(r.best_epoch == 2);  // 4.0 at epoch 4 ties, it does not improve
  CHECK(layer.weight().value() == rec.weights[1]);
  EarlyStopObserver never(0);
  for (int e = 1; e <= 50; ++e) never.on_epoch_end({.epoch = e, .improved = false}, 50);
  CHECK_FALSE(never.stop_requested());
}

TEST_CASE("epoch loop: the plateau observer lowers the next epoch's rate", "[train][epoch_loop]") {
  Setup st(0.1f);
  const Problem& p = st.p;
  Linear& layer = st.layer;
  Adam& adam = st.adam;
  PlateauObserver plateau(adam, {1, 0.5f, 0.0f, 1e-4f});
  Recorder rec(layer);
  run_epoch_loop(layer, adam, p.x, p.y, st.mse_loss(),
                 script({1, 2, 3, 0.5}), {.epochs = 4, .batch_size = 4, .min_batch = 2, .shuffle_seed = 0},
                 {&plateau, &rec});
  // Patience 1: epoch 2 is the first bad epoch, epoch 3 the second -> halved once, for epoch 4.
  std::vector<float> lrs;
  for (const auto& r : rec.records) lrs.push_back(r.lr);
  CHECK(lrs == std::vector<float>{0.1f, 0.1f, 0.1f, 0.05f});
}

TEST_CASE("epoch loop: a non-finite loss stops training with the epoch and batch", "[train][epoch_loop]") {
  Setup st;
  int calls = 0;
  const BatchLoss loss = [&](const Tensor& x, const Tensor& y) {
    Tensor l = mse(st.layer.forward(x), y);
    return ++calls == 3 ? scale(l, std::numeric_limits<float>::infinity()) : l;
  };
  CHECK_THROWS_WITH(run_epoch_loop(st.layer, st.adam, st.p.x, st.p.y, loss, [](double t) { return t; },
                                   {.epochs = 3, .batch_size = 4, .min_batch = 2, .shuffle_seed = 0}, {}),
                    Catch::StartsWith("epoch 2, batch 1: the training loss is inf"));
  CHECK_THROWS_WITH(run_epoch_loop(st.layer, st.adam, st.p.x, st.p.y, st.mse_loss(), [](double) { return std::nan(""); },
                                   {.epochs = 3, .batch_size = 4, .min_batch = 2}, {}),
                    Catch::Equals("epoch 1: the selection loss is not finite"));
}
