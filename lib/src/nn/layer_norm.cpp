#include "handretarget/nn/layer_norm.h"

#include <string>
#include <vector>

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

OnnxValue LayerNorm::lower_onnx(const OnnxValue& x) const {
  OnnxGraph& g = x.graph();
  // Biased variance of the centred values, as core/ops/norm.cpp.
  const OnnxValue d = x - x.mean_last();
  const OnnxValue var = (d * d).mean_last();
  const Index n = options_.features;
  const OnnxValue gamma = g.add_floats("weight", {n}, std::vector<float>(weight_.value().data(), weight_.value().data() + n));
  const OnnxValue beta = g.add_floats("bias", {n}, std::vector<float>(bias_.value().data(), bias_.value().data() + n));
  return d / (var + options_.eps).sqrt() * gamma + beta;
}

PlanValue LayerNorm::lower_plan(PlanBuilder& b, const PlanValue& x) const {
  return b.layer_norm(x, weight_.value(), bias_.value(), options_.eps);
}

}  // namespace handretarget
