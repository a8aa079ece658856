// LayerNorm over the last dimension (feature columns), as torch.nn.LayerNorm(features).
// Parameters "weight" [1,features] (ones) and "bias" [1,features] (zeros); torch stores them as
// [features], same values.
#pragma once

#include "handretarget/nn/layer.h"

namespace handretarget {

struct LayerNormOptions {
  Index features = 0;
  float eps = 1e-5f;
};

class LayerNorm : public Layer {
 public:
  explicit LayerNorm(const LayerNormOptions& options);
  static double parameter_count(const LayerNormOptions& options) { return 2.0 * double(options.features); }
  using Module::parameter_count;  // the built module's count, beside the one from options
  static LayerSpec spec(std::string name, const LayerNormOptions& options);
  // x:[n,features] -> [n,features]; the same on a const layer.
  Tensor forward(const Tensor& x) const;
  Tensor forward(const Tensor& x) override { return static_cast<const LayerNorm&>(*this).forward(x); }
  // x:[..., features] -> the same formula from ReduceMean, Sub, Mul, Sqrt, Div, Add (ONNX's
  // LayerNormalization operator is opset 17 and Sentis-era runtimes may lack it).
  OnnxValue lower_onnx(const OnnxValue& x) const override;
  // x:[n, features] -> the same formula per row, in place (x is consumed).
  PlanValue lower_plan(PlanBuilder& b, const PlanValue& x) const override;
  const Tensor& weight() const { return weight_; }
  const Tensor& bias() const { return bias_; }
  const LayerNormOptions& options() const { return options_; }
  // ParseError naming path when eps is not finite and > 0 (1/sqrt(var + eps) must stay finite
  // for a constant row).
  void check_values(const std::string& path) const override;

 private:
  LayerNormOptions options_;
  Tensor weight_;
  Tensor bias_;
};

}  // namespace handretarget
