// The hand-written inference plans the lowered ones replaced (see legacy_plans.cpp): test-only.
#pragma once

#include <memory>

#include "handretarget/models/fcnn.h"
#include "handretarget/models/inference.h"
#include "handretarget/models/transformer.h"

namespace handretarget::legacy {

std::unique_ptr<InferencePlan> make_fcnn_plan(const Fcnn& model);
std::unique_ptr<InferencePlan> make_transformer_plan(const HandTransformer& model);

}  // namespace handretarget::legacy
