// Adam (torch.optim.Adam semantics, L2 weight decay added to the gradient) and
// ReduceLROnPlateau (torch.optim.lr_scheduler semantics, mode "min", relative threshold).
#pragma once

#include <vector>

#include "handretarget/core/tensor.h"

namespace handretarget {

struct AdamOptions {
  float lr = 1e-3f;
  float beta1 = 0.9f;
  float beta2 = 0.999f;
  float eps = 1e-8f;
  float weight_decay = 0.0f;  // added to the gradient: g + wd * p (not decoupled AdamW)
};

class Adam {
 public:
  Adam(std::vector<Tensor> params, const AdamOptions& options);
  // One update from the parameters' current gradients; parameters without one are skipped.
  void step();
  void zero_grad();
  float lr() const { return options_.lr; }
  void set_lr(float lr) { options_.lr = lr; }
  long steps() const { return step_; }

  // Moments and step count, for checkpoints that resume exactly.
  struct State {
    long step = 0;
    std::vector<Matrix> m;
    std::vector<Matrix> v;
  };
  State state() const { return {step_, m_, v_}; }
  void set_state(State s);

 private:
  std::vector<Tensor> params_;
  AdamOptions options_;
  long step_ = 0;
  std::vector<Matrix> m_;
  std::vector<Matrix> v_;
};

struct PlateauOptions {
  int patience = 10;
  float factor = 0.5f;
  float min_lr = 0.0f;
  float threshold = 1e-4f;  // relative: an improvement must beat best * (1 - threshold)
};

class ReduceLROnPlateau {
 public:
  explicit ReduceLROnPlateau(const PlateauOptions& options) : options_(options) {}
  // Feeds one epoch's metric; returns the (possibly reduced) learning rate to use next.
  float step(float metric, float current_lr);
  int bad_epochs() const { return bad_epochs_; }
  double best() const { return best_; }

 private:
  PlateauOptions options_;
  double best_ = 0.0;
  bool has_best_ = false;
  int bad_epochs_ = 0;
};

}  // namespace handretarget
