#include "handretarget/core/ops/dropout.h"

#include <memory>
#include <string>

#include "handretarget/core/errors.h"

namespace handretarget {

Tensor dropout(const Tensor& x, float p, bool training, Rng& rng) {
  if (!(p >= 0.0f && p < 1.0f)) {
    throw std::invalid_argument("dropout: p must be in [0, 1), got " + std::to_string(p));
  }
  if (!training || p == 0.0f) return x;
  const float keep_scale = 1.0f / (1.0f - p);
  auto mask = std::make_shared<Matrix>(x.rows(), x.cols());
  float* m = mask->data();
  for (Index i = 0, n = mask->size(); i < n; ++i) m[i] = rng.uniform_float() < p ? 0.0f : keep_scale;
  Matrix out = x.value().cwiseProduct(*mask);
  return Tensor::make_result("dropout", std::move(out), {x}, [mask](Inputs& in, const Matrix& g) {
    in[0].accumulate_grad(g.cwiseProduct(*mask));
  });
}

}  // namespace handretarget
