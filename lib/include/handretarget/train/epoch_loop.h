// The epoch loop every training run shares (the regressor's and the synergy autoencoder's), and
// the observers that hang features on it.
//
// A fixed skeleton: for each epoch, shuffle the training rows; for each batch of batch_size rows
// (a last batch smaller than min_batch waits for the next epoch), forward and loss, backward,
// Adam step; then the selection loss; then every observer hears about the epoch, in the order
// given, and any of them may end training after it. Progress lines, checkpoints, the
// learning-rate schedule, early stopping and the loss history are observers, not branches here.
// The loop keeps the weights of the epoch with the lowest selection loss and restores them at
// the end (the module is left in eval mode).
//
// TrainingError when the training loss of a batch or the selection loss is not finite, naming
// the epoch (and batch).
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <vector>

#include "handretarget/core/tensor.h"
#include "handretarget/nn/module.h"
#include "handretarget/train/optimizer.h"

namespace handretarget {

struct EpochRecord {
  int epoch = 0;
  float lr = 0.0f;               // the learning rate this epoch trained with
  double train_loss = 0.0;       // mean training loss over the epoch's batches
  double val_loss = 0.0;         // selection loss (validation, or test with selection "test")
  double train_seconds = 0.0;    // wall time of the epoch's training steps
  double epoch_seconds = 0.0;    // including the selection loss
  double eta_seconds = 0.0;      // for the remaining epochs at the mean epoch time so far
  bool improved = false;         // the lowest selection loss so far
};

class EpochObserver {
 public:
  virtual ~EpochObserver() = default;
  // After every epoch, once the model holds that epoch's weights.
  virtual void on_epoch_end(const EpochRecord& record, int total_epochs) = 0;
  // Asked after on_epoch_end: true ends training after this epoch.
  virtual bool stop_requested() const { return false; }
};

struct EpochLoopOptions {
  int epochs = 1;
  Index batch_size = 64;
  Index min_batch = 2;             // 2 for modules with BatchNorm, which cannot train on one row
  std::uint64_t shuffle_seed = 0;  // the batch order's stream is Rng(shuffle_seed)
  // Called after every optimiser step (the weight average, train/weight_average.h); may be empty.
  std::function<void()> after_step = nullptr;
  // Applied to each batch's inputs on the calling thread before the loss (training.augment); may
  // be empty. Whatever draws random numbers per batch belongs here, not in the loss, which may
  // run on several threads at once.
  std::function<void(Matrix& x)> prepare_inputs = nullptr;
  // Called with each batch after prepare_inputs, on the calling thread; may append rows to both
  // x and y (fine-tuning's rehearsal rows, train/finetune_safety.h), which the loss then sees as
  // rows of the batch. May be empty.
  std::function<void(Matrix& x, Matrix& y)> extend_batch = nullptr;
  // Called after each batch's backward pass, before the optimiser step: a penalty whose gradient
  // is added to the parameters' gradients directly (fine-tuning's L2-SP). May be empty.
  std::function<void()> before_step = nullptr;
  // Whether the loss is a mean over the batch's rows of a per-row term (every loss the trainer
  // builds is). Then, under a ScopedThreads of more than one thread, steps are data-parallel
  // (core/data_parallel.h, Mode::kAuto: one shard of the batch per thread, whole-batch dropout,
  // the gradients added in shard order; a model with BatchNorm runs whole after its first step);
  // otherwise a step runs whole, its ops split over the threads. The loss closure must then be
  // safe to call on several threads at once.
  bool row_mean_loss = false;
};

struct EpochLoopResult {
  int epochs_run = 0;
  int best_epoch = 0;
  double best_loss = std::numeric_limits<double>::infinity();
  // Training-step seconds of epochs 2.. (the first warms caches), or of epoch 1 if it ran alone,
  // and how many epochs that covers: s_per_epoch = train_seconds / timed_epochs.
  double train_seconds = 0.0;
  int timed_epochs = 0;
};

// The forward pass and the loss of one batch: x:[b, inputs] y:[b, targets] -> [1,1].
using BatchLoss = std::function<Tensor(const Tensor& x, const Tensor& y)>;
// The selection loss of the module's current weights (no graph), given the epoch's mean
// training loss (which a run without selection rows selects on).
using SelectionLoss = std::function<double(double train_loss)>;

// x:[n, inputs] y:[n, targets] the training rows, in the order the shuffle starts from; module
// holds the parameters adam updates (its state is what the best epoch keeps).
EpochLoopResult run_epoch_loop(Module& module, Adam& adam, const Matrix& x, const Matrix& y, const BatchLoss& loss,
                               const SelectionLoss& selection, const EpochLoopOptions& options,
                               const std::vector<EpochObserver*>& observers);

// Observers of the features every run can have.

// Calls a function once per epoch (the CLI's progress line).
class ProgressObserver : public EpochObserver {
 public:
  using Fn = std::function<void(const EpochRecord&, int total_epochs)>;
  explicit ProgressObserver(Fn fn) : fn_(std::move(fn)) {}
  void on_epoch_end(const EpochRecord& r, int total) override {
    if (fn_) fn_(r, total);
  }

 private:
  Fn fn_;
};

// Keeps every epoch's record (the metrics file's loss curve).
class HistoryObserver : public EpochObserver {
 public:
  void on_epoch_end(const EpochRecord& r, int) override { history_.push_back(r); }
  const std::vector<EpochRecord>& history() const { return history_; }

 private:
  std::vector<EpochRecord> history_;
};

// ReduceLROnPlateau on the selection loss; the new rate applies from the next epoch.
class PlateauObserver : public EpochObserver {
 public:
  PlateauObserver(Adam& adam, const PlateauOptions& options) : adam_(adam), plateau_(options) {}
  void on_epoch_end(const EpochRecord& r, int) override {
    adam_.set_lr(plateau_.step(static_cast<float>(r.val_loss), adam_.lr()));
  }

 private:
  Adam& adam_;
  ReduceLROnPlateau plateau_;
};

// Ends training once `patience` epochs in a row have not improved the selection loss
// (patience 0: never).
class EarlyStopObserver : public EpochObserver {
 public:
  explicit EarlyStopObserver(int patience) : patience_(patience) {}
  void on_epoch_end(const EpochRecord& r, int) override { since_best_ = r.improved ? 0 : since_best_ + 1; }
  bool stop_requested() const override { return patience_ > 0 && since_best_ >= patience_; }

 private:
  int patience_;
  int since_best_ = 0;
};

}  // namespace handretarget
