// BatchNorm1d over feature columns (PyTorch semantics; see core/ops/norm.h).
#pragma once

#include "handretarget/nn/layer.h"

namespace handretarget {

struct BatchNormOptions {
  Index features = 0;
  float momentum = 0.1f;
  float eps = 1e-5f;
};

class BatchNorm1d : public Layer {
 public:
  explicit BatchNorm1d(const BatchNormOptions& options);
  // Its weight and bias (the running statistics are buffers).
  static double parameter_count(const BatchNormOptions& options) { return 2.0 * double(options.features); }
  using Module::parameter_count;  // the built module's count, beside the one from options
  static LayerSpec spec(std::string name, const BatchNormOptions& options);
  // x:[n,features] -> [n,features]; in training mode updates the running statistics.
  Tensor forward(const Tensor& x) override;
  // Eval mode only: x:[n,features] -> x * s + t with s = weight / sqrt(running_var + eps),
  // t = bias - running_mean * s (two constants, Mul and Add; the inference plan folds the same
  // affine into the next layer).
  OnnxValue lower_onnx(const OnnxValue& x) const override;
  // Eval mode only: the same affine, pending on the value, so that the next dense layer folds it
  // into its weights (W diag(s), W t + b) and no step runs for it.
  PlanValue lower_plan(PlanBuilder& b, const PlanValue& x) const override;
  const Matrix& running_mean() const { return running_mean_; }  // [1,features]
  const Matrix& running_var() const { return running_var_; }    // [1,features]
  const Tensor& weight() const { return weight_; }
  const Tensor& bias() const { return bias_; }
  const BatchNormOptions& options() const { return options_; }
  // Eval divides by sqrt(running_var + eps): ParseError for an eps that is not finite and > 0,
  // or a running variance below 0 (or NaN), naming "<path>.running_var", the value and index.
  void check_values(const std::string& path) const override;

 private:
  BatchNormOptions options_;
  Tensor weight_;
  Tensor bias_;
  Matrix running_mean_;
  Matrix running_var_;
};

}  // namespace handretarget
