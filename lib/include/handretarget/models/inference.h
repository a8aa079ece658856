// Inference without autograd: a model compiled into an immutable plan (core/inference_plan.h:
// InferencePlan, Workspace) that maps one sample to outputs using caller-owned scratch memory,
// so the hot path allocates nothing and any number of threads can share one plan, each with its
// own Workspace.
//
// Results equal Model::forward in eval mode (see tests/models/inference_test.cpp for the
// tolerance the lowered plans guarantee).
#pragma once

#include <memory>

#include "handretarget/core/inference_plan.h"
#include "handretarget/models/model.h"

namespace handretarget {

// The model lowered into a plan (Model::lower_plan: each layer contributes its own steps; the
// FCNN's BatchNorm folds into the next dense layer, the Transformer's attention takes the exact
// shortcuts of nn/attention.h). Lowered plans copy the weights and do not refer to the model
// afterwards. A model without a lowering gets the generic plan, which runs Model::forward
// without a graph (correct, but it allocates) and needs the model to outlive it.
std::unique_ptr<InferencePlan> compile_inference(const Model& model);
// The generic plan whatever the architecture: the reference the lowered plans are tested
// against, and the fallback. The model must outlive it.
std::unique_ptr<InferencePlan> compile_generic_inference(const Model& model);

}  // namespace handretarget
