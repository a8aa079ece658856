#include "handretarget/train/epoch_loop.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <string>

#include "handretarget/core/data_parallel.h"
#include "handretarget/core/errors.h"
#include "handretarget/core/random.h"

namespace handretarget {

namespace {
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
}  // namespace

EpochLoopResult run_epoch_loop(Module& module, Adam& adam, const Matrix& x, const Matrix& y, const BatchLoss& loss,
                               const SelectionLoss& selection, const EpochLoopOptions& options,
                               const std::vector<EpochObserver*>& observers) {
  if (x.rows() != y.rows()) {
    throw ShapeError("run_epoch_loop: " + std::to_string(x.rows()) + " input rows but " + std::to_string(y.rows()) +
                     " target rows");
  }
  Rng shuffle_rng(options.shuffle_seed);
  auto state = module.named_state();
  std::vector<Matrix> best_state;
  EpochLoopResult result;
  const Index n = x.rows();
  const Index bs = options.batch_size;
  std::vector<Index> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), Index{0});
  Matrix xb, yb;
  DataParallelStep step(options.row_mean_loss ? DataParallelStep::Mode::kAuto : DataParallelStep::Mode::kWhole);
  double first_epoch_seconds = 0.0;
  const auto run_start = Clock::now();
  for (int epoch = 1; epoch <= options.epochs; ++epoch) {
    const auto t0 = Clock::now();
    module.train();
    shuffle(order, shuffle_rng);
    double loss_sum = 0.0;
    Index seen = 0;
    for (Index s = 0; s < n; s += bs) {
      const Index b = std::min(bs, n - s);
      if (b < options.min_batch) break;
      xb.resize(b, x.cols());
      yb.resize(b, y.cols());
      for (Index i = 0; i < b; ++i) {
        xb.row(i) = x.row(order[static_cast<std::size_t>(s + i)]);
        yb.row(i) = y.row(order[static_cast<std::size_t>(s + i)]);
      }
      adam.zero_grad();
      if (options.prepare_inputs) options.prepare_inputs(xb);
      if (options.extend_batch) options.extend_batch(xb, yb);
      const float lv = step.run(xb, yb, loss);
      if (!std::isfinite(lv)) {
        throw TrainingError("epoch " + std::to_string(epoch) + ", batch " + std::to_string(s / bs + 1) +
                            ": the training loss is " + std::to_string(lv) + "; try a lower lr");
      }
      if (options.before_step) options.before_step();
      adam.step();
      if (options.after_step) options.after_step();
      loss_sum += double(lv) * double(b);
      seen += b;
    }
    EpochRecord rec;
    rec.epoch = epoch;
    rec.train_seconds = seconds_since(t0);
    if (epoch == 1) {
      first_epoch_seconds = rec.train_seconds;
    } else {
      result.train_seconds += rec.train_seconds;
    }
    rec.train_loss = loss_sum / double(std::max<Index>(1, seen));
    rec.val_loss = selection(rec.train_loss);
    if (!std::isfinite(rec.val_loss)) {
      throw TrainingError("epoch " + std::to_string(epoch) + ": the selection loss is not finite");
    }
    if (rec.val_loss < result.best_loss) {
      result.best_loss = rec.val_loss;
      result.best_epoch = epoch;
      rec.improved = true;
      best_state.clear();
      for (auto& [name, value] : state) best_state.push_back(*value);
    }
    rec.lr = adam.lr();
    rec.epoch_seconds = seconds_since(t0);
    rec.eta_seconds = seconds_since(run_start) / epoch * (options.epochs - epoch);
    result.epochs_run = epoch;
    bool stop = false;
    for (EpochObserver* o : observers) {
      o->on_epoch_end(rec, options.epochs);
      stop = stop || o->stop_requested();
    }
    if (stop) break;
  }
  if (result.epochs_run == 1) result.train_seconds = first_epoch_seconds;
  result.timed_epochs = std::max(1, result.epochs_run - 1);
  for (std::size_t i = 0; i < state.size() && i < best_state.size(); ++i) *state[i].second = best_state[i];
  module.eval();
  return result;
}

}  // namespace handretarget
