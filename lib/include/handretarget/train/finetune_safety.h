// What keeps a fine-tuned model close to what its base model did everywhere the new recordings
// do not reach (docs/adaptation.md): rehearsal rows mixed into every batch (the base model's own
// predictions for glove inputs spread over the whole input range, and base recordings when the
// user has them), an L2-SP penalty toward the base weights, and a guard that returns the base
// model, or a blend of base and tuned weights, unless the tuned one is clearly better on the
// validation rows.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include <Eigen/Core>

#include "handretarget/core/random.h"
#include "handretarget/core/tensor.h"
#include "handretarget/nn/module.h"

namespace handretarget {

// n windows of `context` identical frames (a hand held still), each of a frame's `per_frame`
// glove inputs uniform in [0, 1] (the documented range of the closures and the abduction):
// [n, per_frame * context]. Deterministic for a seed.
Eigen::MatrixXd spread_glove_inputs(long n, int per_frame, int context, std::uint64_t seed);

// Rows appended to every training batch: a batch of b rows gets rows_for(b) = ceil(b * ratio)
// rows drawn uniformly with replacement from the pool (Rng(seed)), after its own rows, so the
// row-mean loss gives the rehearsal rows the share ratio / (1 + ratio) of every step.
// ConfigError for an empty pool, pool inputs and targets of different row counts, or a ratio
// outside [0, 100].
class RehearsalMix {
 public:
  RehearsalMix(Matrix x, Matrix y, double ratio, std::uint64_t seed);
  Index rows_for(Index b) const;
  void extend(Matrix& x, Matrix& y);  // the epoch loop's extend_batch
  Index pool_rows() const { return x_.rows(); }

 private:
  Matrix x_, y_;
  double ratio_;
  Rng rng_;
  Matrix xb_, yb_;
};

// L2-SP: alpha * sum over the parameters of ||w - w0||^2, w0 their values at construction (the
// base weights). add_gradient adds its gradient 2 alpha (w - w0) to each parameter's gradient
// (the epoch loop's before_step). ConfigError for alpha < 0 or not finite.
class L2SpPenalty {
 public:
  L2SpPenalty(std::vector<Tensor> params, double alpha);
  double value() const;
  void add_gradient() const;

 private:
  std::vector<Tensor> params_;
  std::vector<Matrix> base_;
  float alpha_;
};

// The module's buffers (BatchNorm running statistics), and a restore() that puts back the values they had at construction (the epoch loop's after_step).
class FrozenStatistics {
 public:
  explicit FrozenStatistics(Module& module);
  void restore() const;
  std::size_t size() const { return slots_.size(); }

 private:
  std::vector<Matrix*> slots_;
  std::vector<Matrix> values_;
};

struct GuardChoice {
  double weight = 0.0;    // of the tuned weights in the blend: 0 the base, 1 the tuned model
  double loss = 0.0;      // the validation loss of the returned weights
  std::vector<double> losses;  // per weight tried, in the order of `weights`
};

// The guard. state: the module's state entries (weights and BatchNorm statistics); base and
// tuned: their values in the base and the tuned model. For each w in weights (each in (0, 1]),
// state = base + w (tuned - base) and loss() is its validation loss. The lowest wins if it is
// below (1 - min_gain) * base_loss; otherwise, and for an empty weights list, the state becomes
// the base values bit for bit (weight 0, loss base_loss). A weight of 1 sets the tuned values
// exactly. ConfigError for min_gain outside [0, 1), a weight outside (0, 1] or sizes that differ.
GuardChoice guard_blend(const std::vector<Matrix*>& state, const std::vector<Matrix>& base,
                        const std::vector<Matrix>& tuned, const std::vector<double>& weights, double min_gain,
                        double base_loss, const std::function<double()>& loss);

}  // namespace handretarget
