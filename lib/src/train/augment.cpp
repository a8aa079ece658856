#include "handretarget/train/augment.h"

#include <algorithm>
#include <string>
#include <vector>

#include "handretarget/core/errors.h"

namespace handretarget {

InputAugmenter::InputAugmenter(const AugmentOptions& options, int frame_inputs, std::uint64_t seed)
    : options_(options), frame_inputs_(frame_inputs), rng_(seed) {}

Matrix InputAugmenter::apply(const Matrix& x) {
  if (!options_.enabled()) return x;
  if (frame_inputs_ <= 0 || x.cols() % frame_inputs_ != 0) {
    throw ShapeError("augment: a batch of " + std::to_string(x.cols()) + " columns is not whole frames of " +
                     std::to_string(frame_inputs_) + " glove inputs");
  }
  // Drawn in a fixed order (gains, offsets, then the noise row by row) so a seed fixes the result.
  std::vector<float> gain(static_cast<std::size_t>(frame_inputs_), 1.0f);
  std::vector<float> offset(static_cast<std::size_t>(frame_inputs_), 0.0f);
  for (int k = 0; k < frame_inputs_; ++k) {
    if (options_.gain > 0.0) gain[k] = static_cast<float>(rng_.uniform(1.0 - options_.gain, 1.0 + options_.gain));
  }
  for (int k = 0; k < frame_inputs_; ++k) {
    if (options_.offset > 0.0) offset[k] = static_cast<float>(rng_.uniform(-options_.offset, options_.offset));
  }
  Matrix out(x.rows(), x.cols());
  for (Index i = 0; i < x.rows(); ++i) {
    for (Index c = 0; c < x.cols(); ++c) {
      const auto k = static_cast<std::size_t>(c % frame_inputs_);
      float v = gain[k] * x(i, c) + offset[k];
      if (options_.noise > 0.0) v += static_cast<float>(options_.noise * rng_.normal());
      out(i, c) = std::clamp(v, 0.0f, 1.0f);
    }
  }
  return out;
}

}  // namespace handretarget
