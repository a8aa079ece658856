// Softmax over each row.
#pragma once

#include "handretarget/core/tensor.h"

namespace handretarget {

// x:[n,m] -> [n,m]   each row exp(x - max) / sum exp(x - max); rows of -inf entries are not
// allowed to be all -inf (the result would be NaN, as in PyTorch).
Tensor softmax_rows(const Tensor& x);

}  // namespace handretarget
