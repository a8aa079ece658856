// Matrix products.
#pragma once

#include "handretarget/core/tensor.h"

namespace handretarget {

// a:[n,k] b:[k,m] -> [n,m]
Tensor matmul(const Tensor& a, const Tensor& b);
// x:[n,in] w:[out,in] b:[1,out] (or undefined) -> [n,out]   x w^T + b, as torch.nn.functional.linear
Tensor linear(const Tensor& x, const Tensor& w, const Tensor& b);

}  // namespace handretarget
