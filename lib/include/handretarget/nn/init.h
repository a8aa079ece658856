// Parameter initialisation, matching PyTorch's defaults so that training behaves alike.
#pragma once

#include "handretarget/core/random.h"
#include "handretarget/core/tensor.h"

namespace handretarget {

// Uniform(-bound, bound) entries from rng.
Matrix uniform_matrix(Index rows, Index cols, float bound, Rng& rng);
// nn.Linear's default: kaiming_uniform_(a = sqrt(5)) on weight [out,in], which reduces to
// U(-1/sqrt(in), 1/sqrt(in)); the bias uses the same bound.
inline float linear_init_bound(Index fan_in) {
  return fan_in > 0 ? 1.0f / std::sqrt(static_cast<float>(fan_in)) : 0.0f;
}

}  // namespace handretarget
