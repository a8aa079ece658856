// An exponential moving average of a module's weights (training.ema_decay): after every Adam
// step, avg <- d * avg + (1 - d) * w with d = min(decay, (1 + t) / (10 + t)) at the t-th update
// (t = 1, 2, ...; tf.train.ExponentialMovingAverage's num_updates rule), starting from the
// weights the module had when the average was made. The short effective horizon of the first
// updates keeps the average from holding on to the random initialisation.
//
// The average covers every entry of named_state(), buffers included (BatchNorm's running
// statistics), so the averaged module is one consistent set of weights.
//
// What trains is the raw weights; what is selected, checkpointed and written is the average:
// apply() puts the average into the module (keeping the raw weights), restore() puts the raw
// weights back before the next training step.
#pragma once

#include <vector>

#include "handretarget/core/tensor.h"
#include "handretarget/nn/module.h"
#include "handretarget/train/epoch_loop.h"

namespace handretarget {

class WeightEma {
 public:
  // decay in (0, 1); ConfigError otherwise (training.ema_decay).
  WeightEma(Module& module, double decay);
  // Folds the module's current weights into the average (after an optimiser step).
  void update();
  // The decay the t-th update uses.
  static double decay_at(double decay, long t);
  long updates() const { return updates_; }
  const std::vector<Matrix>& average() const { return average_; }
  // Average in, raw weights kept; restore() undoes it. apply() twice without restore() is a
  // TrainingError (the raw weights would be lost).
  void apply();
  void restore();
  bool applied() const { return applied_; }

 private:
  std::vector<std::pair<std::string, Matrix*>> state_;
  double decay_;
  long updates_ = 0;
  std::vector<Matrix> average_;
  std::vector<Matrix> raw_;
  bool applied_ = false;
};

// The epoch loop's side of the average: the selection loss sees the averaged weights (the
// trainer calls apply() before it), the observers before this one (the model file writer) see
// them too, and this observer, placed last, puts the raw weights back for the next epoch. At the
// end the loop restores the best epoch's state, which is an average.
class EmaRestoreObserver : public EpochObserver {
 public:
  explicit EmaRestoreObserver(WeightEma& ema) : ema_(ema) {}
  void on_epoch_end(const EpochRecord&, int) override {
    if (ema_.applied()) ema_.restore();
  }

 private:
  WeightEma& ema_;
};

}  // namespace handretarget
