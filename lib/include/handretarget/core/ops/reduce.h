// Reductions and regression losses. All return [1,1].
#pragma once

#include "handretarget/core/tensor.h"

namespace handretarget {

// a:[n,m] -> [1,1]
Tensor sum(const Tensor& a);
// a:[n,m] -> [1,1]
Tensor mean(const Tensor& a);
// pred:[n,m] target:[n,m] -> [1,1]   mean((pred - target)^2); target gets no gradient
Tensor mse(const Tensor& pred, const Tensor& target);
// pred:[n,m] target:[n,m] w:[1,m] -> [1,1]   mean(w * (pred - target)^2) over all n*m entries
Tensor weighted_mse(const Tensor& pred, const Tensor& target, const RowVector& w);

}  // namespace handretarget
