// Inference without autograd: a model compiled into an immutable plan that maps one sample
// (or a batch) to outputs using caller-owned scratch memory, so the hot path allocates nothing
// and any number of threads can share one plan, each with its own Workspace.
//
// Results equal Model::forward in eval mode (see tests/models/inference_test.cpp for the
// tolerance each architecture's fast path guarantees).
#pragma once

#include <memory>

#include "handretarget/models/model.h"

namespace handretarget {

// Scratch buffers for one thread of inference. Created by the plan, reused across calls.
class Workspace {
 public:
  virtual ~Workspace() = default;
};

class InferencePlan {
 public:
  virtual ~InferencePlan() = default;
  virtual Index input_size() const = 0;   // 4 * context
  virtual Index output_size() const = 0;
  virtual std::unique_ptr<Workspace> make_workspace() const = 0;
  // x: input_size() floats, y: output_size() floats. No allocation, no locks.
  virtual void run(const float* x, float* y, Workspace& ws) const = 0;
};

// The fastest plan available for model's architecture. Dedicated plans copy the weights and do
// not refer to the model afterwards; architectures without one get a generic plan that runs
// Model::forward without a graph (correct, but it allocates) and needs the model to outlive it.
// Dedicated plans: the FCNN (eval BatchNorm folded into the next layer) and the Transformer
// (attention shortcuts that are exact; see lib/src/models/inference_transformer.cpp).
std::unique_ptr<InferencePlan> compile_inference(const Model& model);
// The generic plan whatever the architecture: the reference the dedicated plans are tested
// against, and the fallback. The model must outlive it.
std::unique_ptr<InferencePlan> compile_generic_inference(const Model& model);

}  // namespace handretarget
