// Dropout layer; owns a seeded generator so masks are reproducible for a given seed.
#pragma once

#include "handretarget/core/random.h"
#include "handretarget/nn/module.h"

namespace handretarget {

struct DropoutOptions {
  float p = 0.5f;
  std::uint64_t seed = 0;
};

class Dropout : public Module {
 public:
  explicit Dropout(const DropoutOptions& options) : options_(options), rng_(options.seed) {}
  // x:[n,m] -> [n,m]; identity in eval mode.
  Tensor forward(const Tensor& x);
  // Eval mode: the identity, no node.
  OnnxValue lower_onnx(const OnnxValue& x) const { return x; }
  PlanValue lower_plan(PlanBuilder&, const PlanValue& x) const { return x; }
  float p() const { return options_.p; }
  Rng& rng() { return rng_; }

 private:
  DropoutOptions options_;
  Rng rng_;
};

}  // namespace handretarget
