// Fully connected layer y = act(x W^T + b), W:[out,in], b:[1,out] (PyTorch layout and init); the
// activation (none, LeakyReLU, GELU) is fused in each form: one op in forward, one dense step in
// the inference plan.
#pragma once

#include "handretarget/core/random.h"
#include "handretarget/nn/layer.h"

namespace handretarget {

enum class LinearActivation { kNone, kLeakyRelu, kGelu };

struct LinearOptions {
  Index in = 0;
  Index out = 0;
  bool bias = true;
  LinearActivation act = LinearActivation::kNone;  // after the bias; kLeakyRelu needs the bias
  float slope = 0.01f;                              // kLeakyRelu's negative slope
};

class Linear : public Layer {
 public:
  // Draws the weight, then the bias, from rng (PyTorch's default init; see nn/init.h).
  Linear(const LinearOptions& options, Rng& rng);
  // in * out weights, plus out biases.
  static double parameter_count(const LinearOptions& options);
  using Module::parameter_count;  // the built module's count, beside the one from options
  // A spec that builds Linear(options, rng) when its turn comes.
  static LayerSpec spec(std::string name, const LinearOptions& options, Rng& rng,
                        ModuleRole role = ModuleRole::kBody);
  // x:[n,in] -> [n,out]; the same on a const layer (a Linear changes nothing when it runs).
  Tensor forward(const Tensor& x) const;
  Tensor forward(const Tensor& x) override { return static_cast<const Linear&>(*this).forward(x); }
  // x:[..., in] -> [..., out]: MatMul by W^T (an [in,out] initializer), Add b, then LeakyRelu or
  // the GELU formula (core/ops/activation.h).
  OnnxValue lower_onnx(const OnnxValue& x) const override;
  // x:[n, in] -> [n, out]: one dense step with the activation fused.
  PlanValue lower_plan(PlanBuilder& b, const PlanValue& x) const override;
  // The same step with a caller's activation and residual fused instead (the layer's own
  // activation must be none).
  PlanValue lower_plan(PlanBuilder& b, const PlanValue& x, const PlanDense& options) const;
  const Tensor& weight() const { return weight_; }
  const Tensor& bias() const { return bias_; }
  const LinearOptions& options() const { return options_; }

 private:
  LinearOptions options_;
  Tensor weight_;
  Tensor bias_;
};

}  // namespace handretarget
