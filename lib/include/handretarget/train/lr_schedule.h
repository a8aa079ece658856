// The cosine learning-rate schedule with linear warm-up (training.schedule "cosine"), beside the
// plateau decay (optimizer.h). Per epoch e = 1..E with W warm-up epochs and base rate lr:
//   e <= W: lr * e / W                                   (linear warm-up)
//   e >  W: lr * (1 + cos(pi * (e - W - 1) / (E - W))) / 2  (from lr at e = W + 1 towards 0)
// The last epoch trains at a small positive rate, not at 0.
#pragma once

#include "handretarget/train/epoch_loop.h"
#include "handretarget/train/optimizer.h"

namespace handretarget {

float cosine_warmup_lr(float base_lr, int epoch, int epochs, int warmup_epochs);

// Sets the rate of the next epoch after each epoch; the trainer sets epoch 1's before the loop.
class CosineObserver : public EpochObserver {
 public:
  CosineObserver(Adam& adam, float base_lr, int epochs, int warmup_epochs)
      : adam_(adam), base_(base_lr), epochs_(epochs), warmup_(warmup_epochs) {}
  void on_epoch_end(const EpochRecord& r, int) override {
    adam_.set_lr(cosine_warmup_lr(base_, r.epoch + 1, epochs_, warmup_));
  }

 private:
  Adam& adam_;
  float base_;
  int epochs_;
  int warmup_;
};

}  // namespace handretarget
