#include "handretarget/core/ops/dropout.h"

#include <memory>
#include <string>

#include "handretarget/core/errors.h"

namespace handretarget {

void dropout_mask(float* mask, Index n, float p, Rng& rng) {
  // One 24-bit uniform per entry, the stream every earlier model was trained with (two 32-bit
  // draws per call would halve the generator's ~1% of an FCNN step, but change every mask).
  const float keep_scale = 1.0f / (1.0f - p);
  for (Index i = 0; i < n; ++i) mask[i] = rng.uniform_float() < p ? 0.0f : keep_scale;
}

Tensor dropout(const Tensor& x, float p, bool training, Rng& rng) {
  if (!(p >= 0.0f && p < 1.0f)) {
    throw std::invalid_argument("dropout: p must be in [0, 1), got " + std::to_string(p));
  }
  if (!training || p == 0.0f) return x;
  auto mask = std::make_shared<Matrix>(x.rows(), x.cols());
  dropout_mask(mask->data(), mask->size(), p, rng);
  Matrix out = x.value().cwiseProduct(*mask);
  return Tensor::make_result("dropout", std::move(out), {x}, [mask](Inputs& in, const Matrix& g) {
    in[0].accumulate_grad(g.cwiseProduct(*mask));
  });
}

}  // namespace handretarget
