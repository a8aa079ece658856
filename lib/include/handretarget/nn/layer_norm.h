// LayerNorm over the last dimension (feature columns), as torch.nn.LayerNorm(features).
// Parameters "weight" [1,features] (ones) and "bias" [1,features] (zeros); torch stores them as
// [features], same values.
#pragma once

#include "handretarget/nn/module.h"

namespace handretarget {

struct LayerNormOptions {
  Index features = 0;
  float eps = 1e-5f;
};

class LayerNorm : public Module {
 public:
  explicit LayerNorm(const LayerNormOptions& options);
  // x:[n,features] -> [n,features]
  Tensor forward(const Tensor& x) const;
  // x:[..., features] -> the same formula from ReduceMean, Sub, Mul, Sqrt, Div, Add (ONNX's
  // LayerNormalization operator is opset 17 and Sentis-era runtimes may lack it).
  OnnxValue lower_onnx(const OnnxValue& x) const;
  // x:[n, features] -> the same formula per row, in place (x is consumed).
  PlanValue lower_plan(PlanBuilder& b, const PlanValue& x) const;
  const Tensor& weight() const { return weight_; }
  const Tensor& bias() const { return bias_; }
  const LayerNormOptions& options() const { return options_; }

 private:
  LayerNormOptions options_;
  Tensor weight_;
  Tensor bias_;
};

}  // namespace handretarget
