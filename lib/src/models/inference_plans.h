// The dedicated inference plans compile_inference chooses from (private to lib/src/models).
#pragma once

#include <memory>

#include "handretarget/models/fcnn.h"
#include "handretarget/models/inference.h"
#include "handretarget/models/transformer.h"

namespace handretarget {

// Copies the weights; the plan does not refer to the model afterwards.
std::unique_ptr<InferencePlan> make_fcnn_plan(const Fcnn& model);
// Copies the weights. At context 1 the attention is V then out_proj (softmax over one key is 1),
// folded into one dense layer; for T > 1 the last layer runs only the newest frame's query.
std::unique_ptr<InferencePlan> make_transformer_plan(const HandTransformer& model);

}  // namespace handretarget
