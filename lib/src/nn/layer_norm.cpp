#include "handretarget/nn/layer_norm.h"

#include <cmath>
#include <string>
#include <vector>

#include "handretarget/core/errors.h"
#include "handretarget/core/json_reader.h"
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

void LayerNorm::check_values(const std::string& path) const {
  if (!(std::isfinite(options_.eps) && options_.eps > 0.0f)) {
    throw ParseError("LayerNorm " + path + " has eps " + format_float(options_.eps) + "; it must be finite and > 0");
  }
  Module::check_values(path);
}

LayerSpec LayerNorm::spec(std::string name, const LayerNormOptions& options) {
  return {std::move(name), parameter_count(options), [options] { return std::make_unique<LayerNorm>(options); }};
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
