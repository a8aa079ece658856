// Elementwise ops. Binary ops take equal shapes, or b:[1,n] broadcast over a's rows.
#pragma once

#include "handretarget/core/tensor.h"

namespace handretarget {

// a:[n,m] b:[n,m]|[1,m] -> [n,m]
Tensor add(const Tensor& a, const Tensor& b);
// a:[n,m] b:[n,m]|[1,m] -> [n,m]
Tensor sub(const Tensor& a, const Tensor& b);
// a:[n,m] b:[n,m]|[1,m] -> [n,m]   (Hadamard product)
Tensor mul(const Tensor& a, const Tensor& b);
// a:[n,m] -> [n,m]   s * a
Tensor scale(const Tensor& a, float s);
// a:[n,m] -> [n,m]   max(a, 0)
Tensor relu(const Tensor& a);
// a:[n,m] -> [n,m]   a if a > 0 else slope * a (PyTorch's default slope is 0.01)
Tensor leaky_relu(const Tensor& a, float slope = 0.01f);
// a:[n,m] -> [n,m]   a^2
Tensor square(const Tensor& a);

}  // namespace handretarget
