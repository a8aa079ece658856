#include "handretarget/core/ops/activation.h"

#include <cmath>

#include <unsupported/Eigen/SpecialFunctions>

namespace handretarget {

namespace {
constexpr float kInvSqrt2 = 0.70710678118654752f;
constexpr float kInvSqrt2Pi = 0.39894228040143268f;
}  // namespace

// a:[n,m] -> [n,m]
Tensor gelu(const Tensor& a) {
  // Eigen's float erf is a vectorised rational approximation (a few ulp; the one TensorFlow
  // and XLA use), ~10x faster than std::erf; the inference plans use the same one.
  Matrix out = (0.5f * a.value().array() * (1.0f + (a.value().array() * kInvSqrt2).erf())).matrix();
  return Tensor::make_result("gelu", std::move(out), {a}, [](Inputs& in, const Matrix& g) {
    // d/dx x Phi(x) = Phi(x) + x phi(x); recomputed from the input instead of saving Phi.
    const Matrix& x = in[0].value();
    in[0].accumulate_grad(((0.5f * (1.0f + (x.array() * kInvSqrt2).erf()) +
                            x.array() * kInvSqrt2Pi * (-0.5f * x.array().square()).exp()) *
                           g.array())
                              .matrix());
  });
}

}  // namespace handretarget
