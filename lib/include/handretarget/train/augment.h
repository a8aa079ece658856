// Input augmentation that respects the glove (training.augment): each training batch's inputs,
// before the forward pass, get
//   - a gain and an offset per glove input (ThumbClosure, IndexClosure, MiddleClosure,
//     ThumbAbduction), drawn once per batch: x <- g * x + o, g uniform in [1 - gain, 1 + gain],
//     o uniform in [-offset, offset] (how the glove sits differs between sessions; the same draw
//     applies to every frame of a context window, as a session's sensor shift would);
//   - Gaussian noise of standard deviation `noise` per value;
//   - then a clip to [0, 1], the range the glove reports.
// Seeded: the same seed and batch sequence give the same augmented batches. All three zero (the
// default) is off and leaves the batch untouched.
#pragma once

#include <cstdint>

#include "handretarget/core/random.h"
#include "handretarget/core/tensor.h"

namespace handretarget {

struct AugmentOptions {
  double noise = 0.0;   // standard deviation of the per-value Gaussian noise
  double gain = 0.0;    // half-width of the per-batch gain around 1
  double offset = 0.0;  // half-width of the per-batch offset around 0
  bool enabled() const { return noise > 0.0 || gain > 0.0 || offset > 0.0; }
};

class InputAugmenter {
 public:
  // frame_inputs: the glove inputs per frame (kGloveInputs); a batch's columns are frames of
  // that many inputs, oldest first. ShapeError from apply() when the column count is not a
  // multiple of it.
  InputAugmenter(const AugmentOptions& options, int frame_inputs, std::uint64_t seed);
  Matrix apply(const Matrix& x);

 private:
  AugmentOptions options_;
  int frame_inputs_;
  Rng rng_;
};

}  // namespace handretarget
