#include "handretarget/nn/dropout.h"

#include "handretarget/core/ops/dropout.h"

namespace handretarget {

Tensor Dropout::forward(const Tensor& x) { return dropout(x, options_.p, is_training(), rng_); }

}  // namespace handretarget
