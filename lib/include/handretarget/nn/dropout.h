// Dropout layer; owns a seeded generator so masks are reproducible for a given seed.
#pragma once

#include "handretarget/core/random.h"
#include "handretarget/nn/layer.h"

namespace handretarget {

struct DropoutOptions {
  float p = 0.5f;
  std::uint64_t seed = 0;
};

class Dropout : public Layer {
 public:
  explicit Dropout(const DropoutOptions& options) : options_(options), rng_(options.seed) {}
  // No parameters.
  static LayerSpec spec(std::string name, const DropoutOptions& options) {
    return {std::move(name), 0.0, [options] { return std::make_unique<Dropout>(options); }};
  }
  // x:[n,m] -> [n,m]; identity in eval mode.
  Tensor forward(const Tensor& x) override;
  // Eval mode: the identity, no node.
  OnnxValue lower_onnx(const OnnxValue& x) const override { return x; }
  PlanValue lower_plan(PlanBuilder&, const PlanValue& x) const override { return x; }
  float p() const { return options_.p; }
  Rng& rng() { return rng_; }

 private:
  DropoutOptions options_;
  Rng rng_;
};

}  // namespace handretarget
