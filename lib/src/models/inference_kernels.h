// Building blocks of the inference plans (private to lib/src/models): dense layers over a few
// rows, activations and LayerNorm in place. Nothing here allocates after construction.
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

using VectorMap = Eigen::Map<Eigen::VectorXf>;
using ConstVectorMap = Eigen::Map<const Eigen::VectorXf>;

// y = W x + b, W:[out,in] row-major (one contiguous row per output, as torch stores it).
struct Dense {
  Matrix w;
  Eigen::VectorXf b;

  Dense() = default;
  Dense(const Matrix& weight, const Matrix& bias) : w(weight) {
    b = bias.size() ? Eigen::VectorXf(bias.transpose()) : Eigen::VectorXf::Zero(weight.rows());
  }
  Index in() const { return w.cols(); }
  Index out() const { return w.rows(); }

  // One row: x has in() floats, y out() floats; x and y must not overlap.
  void run(const float* x, float* y) const {
    VectorMap yv(y, out());
    yv = b;
    yv.noalias() += w * ConstVectorMap(x, in());
  }
  // rows rows of x (stride in()) -> rows rows of y (stride out()). Loops weights outermost so
  // each weight row is read once for all rows (a window of T frames stays in L1).
  void run_rows(const float* x, Index rows, float* y) const {
    if (rows == 1) {
      run(x, y);
      return;
    }
    const Index n_in = in(), n_out = out();
    for (Index o = 0; o < n_out; ++o) {
      const auto wr = w.row(o);
      for (Index t = 0; t < rows; ++t) {
        y[t * n_out + o] = b(o) + wr.dot(Eigen::Map<const RowVector>(x + t * n_in, n_in));
      }
    }
  }
};

// PyTorch's LeakyReLU, the same select as core/ops/elementwise.cpp.
inline void leaky_relu_inplace(float* x, Index n, float slope) {
  Eigen::Map<Eigen::ArrayXf> a(x, n);
  a = (a > 0.0f).select(a, a * slope);
}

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
