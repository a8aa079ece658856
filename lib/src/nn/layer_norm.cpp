#include "handretarget/nn/layer_norm.h"

#include <string>

#include "handretarget/core/errors.h"
#include "handretarget/core/ops/norm.h"

namespace handretarget {

LayerNorm::LayerNorm(const LayerNormOptions& options) : options_(options) {
  if (options.features <= 0) {
    throw ConfigError("LayerNorm: features must be positive, got " +
                      std::to_string(options.features));
  }
  weight_ = register_parameter("weight", Tensor::constant(1, options.features, 1.0f));
  bias_ = register_parameter("bias", Tensor::zeros(1, options.features));
}

Tensor LayerNorm::forward(const Tensor& x) const {
  return layer_norm(x, weight_, bias_, options_.eps);
}

}  // namespace handretarget
