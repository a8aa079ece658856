#include "handretarget/nn/linear.h"

#include <string>

#include "handretarget/core/errors.h"
#include "handretarget/core/ops/activation.h"
#include "handretarget/core/ops/matmul.h"
#include "handretarget/nn/init.h"

namespace handretarget {

Linear::Linear(const LinearOptions& options, Rng& rng) : options_(options) {
  if (options.in <= 0 || options.out <= 0) {
    throw ConfigError("Linear: in and out must be positive, got in=" + std::to_string(options.in) +
                      " out=" + std::to_string(options.out));
  }
  if (options.act == LinearActivation::kLeakyRelu && !options.bias) {
    throw ConfigError("Linear: a fused LeakyReLU needs the bias");
  }
  const float bound = linear_init_bound(options.in);
  weight_ = register_parameter("weight", Tensor(uniform_matrix(options.out, options.in, bound, rng)));
  if (options.bias) {
    bias_ = register_parameter("bias", Tensor(uniform_matrix(1, options.out, bound, rng)));
  }
}

double Linear::parameter_count(const LinearOptions& o) {
  return double(o.in) * double(o.out) + (o.bias ? double(o.out) : 0.0);
}

LayerSpec Linear::spec(std::string name, const LinearOptions& options, Rng& rng, ModuleRole role) {
  return {std::move(name), parameter_count(options),
          [options, &rng] { return std::make_unique<Linear>(options, rng); }, role};
}

Tensor Linear::forward(const Tensor& x) const {
  switch (options_.act) {
    case LinearActivation::kLeakyRelu:
      // One fused op (product, bias, activation): a graph node and a pass fewer.
      return linear_leaky_relu(x, weight_, bias_, options_.slope);
    case LinearActivation::kGelu:
      return gelu(linear(x, weight_, bias_));
    case LinearActivation::kNone:
      break;
  }
  return linear(x, weight_, bias_);
}

OnnxValue Linear::lower_onnx(const OnnxValue& x) const {
  OnnxGraph& g = x.graph();
  OnnxValue y = x.matmul(g.add_matrix("weight_t", weight_.value(), true));
  if (bias_.defined()) {
    y = y + g.add_floats("bias", {options_.out},
                         std::vector<float>(bias_.value().data(), bias_.value().data() + options_.out));
  }
  switch (options_.act) {
    case LinearActivation::kLeakyRelu:
      return g.op("LeakyRelu", {y}, {OnnxAttribute::of_float("alpha", options_.slope)});
    case LinearActivation::kGelu:
      return lower_gelu_onnx(y);
    case LinearActivation::kNone:
      break;
  }
  return y;
}

PlanValue Linear::lower_plan(PlanBuilder& b, const PlanValue& x) const {
  PlanDense d;
  if (options_.act == LinearActivation::kLeakyRelu) d = {.act = PlanAct::leaky_relu, .slope = options_.slope};
  if (options_.act == LinearActivation::kGelu) d = {.act = PlanAct::gelu};
  return lower_plan(b, x, d);
}

PlanValue Linear::lower_plan(PlanBuilder& b, const PlanValue& x, const PlanDense& options) const {
  return b.dense(x, weight_.value(), bias_.defined() ? bias_.value() : Matrix(), options);
}

}  // namespace handretarget
