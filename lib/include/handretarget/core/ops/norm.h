// Normalisation ops.
#pragma once

#include "handretarget/core/tensor.h"

namespace handretarget {

// x:[n,c] gamma:[1,c] beta:[1,c] running_mean:[1,c] running_var:[1,c] -> [n,c]   BatchNorm1d as in PyTorch.
// training: normalise with the batch mean and biased variance, then update the running stats
//   with running = (1 - momentum) * running + momentum * batch_stat (unbiased variance); n >= 2.
// eval: normalise with running_mean / running_var; nothing is updated.
Tensor batch_norm(const Tensor& x, const Tensor& gamma, const Tensor& beta, Matrix& running_mean,
                  Matrix& running_var, bool training, float momentum = 0.1f, float eps = 1e-5f);

// x:[n,c] gamma:[1,c] beta:[1,c] -> [n,c]   LayerNorm over each row, as torch.nn.LayerNorm(c):
// (x - mean) / sqrt(var + eps) * gamma + beta with the biased (population) variance.
Tensor layer_norm(const Tensor& x, const Tensor& gamma, const Tensor& beta, float eps = 1e-5f);

}  // namespace handretarget
