#include "handretarget/nn/linear.h"

#include <string>

#include "handretarget/core/errors.h"
#include "handretarget/core/ops/matmul.h"
#include "handretarget/nn/init.h"

namespace handretarget {

Linear::Linear(const LinearOptions& options, Rng& rng) : options_(options) {
  if (options.in <= 0 || options.out <= 0) {
    throw ConfigError("Linear: in and out must be positive, got in=" + std::to_string(options.in) +
                      " out=" + std::to_string(options.out));
  }
  const float bound = linear_init_bound(options.in);
  weight_ = register_parameter("weight", Tensor(uniform_matrix(options.out, options.in, bound, rng)));
  if (options.bias) {
    bias_ = register_parameter("bias", Tensor(uniform_matrix(1, options.out, bound, rng)));
  }
}

Tensor Linear::forward(const Tensor& x) const { return linear(x, weight_, bias_); }

OnnxValue Linear::lower_onnx(const OnnxValue& x) const {
  OnnxGraph& g = x.graph();
  const OnnxValue y = x.matmul(g.add_matrix("weight_t", weight_.value(), true));
  return bias_.defined() ? y + g.add_floats("bias", {options_.out},
                                            std::vector<float>(bias_.value().data(),
                                                               bias_.value().data() + options_.out))
                         : y;
}

PlanValue Linear::lower_plan(PlanBuilder& b, const PlanValue& x, const PlanDense& options) const {
  return b.dense(x, weight_.value(), bias_.defined() ? bias_.value() : Matrix(), options);
}

}  // namespace handretarget
