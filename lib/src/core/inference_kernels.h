// Building blocks of the inference plans (private to lib/src/core): GELU and LayerNorm in
// place (the dense layers, with LeakyReLU and GELU fused, are in inference_matvec.h; the kernel
// tests use gelu_inplace as the graph's formula). Nothing here allocates.
//
// The formulas are the training graph's (core/ops), written for row-major float buffers, so a
// plan agrees with Model::forward in eval mode up to float rounding of reordered sums.
#pragma once

#include <algorithm>
#include <cmath>

#include <Eigen/Core>
#include <unsupported/Eigen/SpecialFunctions>

#include "handretarget/core/tensor.h"

namespace handretarget::inference {

// Exact (erf) GELU with Eigen's vectorised float erf, the formula of core/ops/activation.cpp.
inline void gelu_inplace(float* x, Index n) {
  constexpr float kInvSqrt2 = 0.70710678118654752f;
  Eigen::Map<Eigen::ArrayXf> a(x, n);
  a = 0.5f * a * (1.0f + (a * kInvSqrt2).erf());
}

// LayerNorm over each of rows rows of width n (biased variance), as core/ops/norm.cpp.
inline void layer_norm_rows(float* x, Index rows, Index n, const Eigen::VectorXf& gamma,
                            const Eigen::VectorXf& beta, float eps) {
  for (Index r = 0; r < rows; ++r) {
    Eigen::Map<Eigen::ArrayXf> a(x + r * n, n);
    const float mu = a.mean();
    a -= mu;
    const float rstd = 1.0f / std::sqrt(a.square().mean() + eps);
    a = a * rstd * gamma.array() + beta.array();
  }
}

}  // namespace handretarget::inference
