// Matrix products. Large products split by rows over the threads of a live ScopedThreads
// (core/parallel.h); the split is fixed for a thread count, so results are deterministic.
#pragma once

#include "handretarget/core/tensor.h"

namespace handretarget {

// a:[n,k] b:[k,m] -> [n,m]
Tensor matmul(const Tensor& a, const Tensor& b);
// x:[n,in] w:[out,in] b:[1,out] (or undefined) -> [n,out]   x w^T + b, as torch.nn.functional.linear
Tensor linear(const Tensor& x, const Tensor& w, const Tensor& b);
// x:[n,in] w:[out,in] b:[1,out] (or undefined) -> [n,out]   leaky_relu(x w^T + b, slope) in one op:
// bias and activation applied while the product's block is in cache, one graph node.
Tensor linear_leaky_relu(const Tensor& x, const Tensor& w, const Tensor& b, float slope = 0.01f);

}  // namespace handretarget
