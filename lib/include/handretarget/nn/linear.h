// Fully connected layer y = x W^T + b, W:[out,in], b:[1,out] (PyTorch layout and init).
#pragma once

#include "handretarget/core/random.h"
#include "handretarget/nn/module.h"

namespace handretarget {

struct LinearOptions {
  Index in = 0;
  Index out = 0;
  bool bias = true;
};

class Linear : public Module {
 public:
  // Draws the weight, then the bias, from rng (PyTorch's default init; see nn/init.h).
  Linear(const LinearOptions& options, Rng& rng);
  // x:[n,in] -> [n,out]
  Tensor forward(const Tensor& x) const;
  // x:[..., in] -> [..., out]: MatMul by W^T (an [in,out] initializer), Add b.
  OnnxValue lower_onnx(const OnnxValue& x) const;
  // x:[n, in] -> [n, out]: one dense step, with the activation and residual of options fused.
  PlanValue lower_plan(PlanBuilder& b, const PlanValue& x, const PlanDense& options = {}) const;
  const Tensor& weight() const { return weight_; }
  const Tensor& bias() const { return bias_; }
  const LinearOptions& options() const { return options_; }

 private:
  LinearOptions options_;
  Tensor weight_;
  Tensor bias_;
};

}  // namespace handretarget
