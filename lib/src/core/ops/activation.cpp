#include "handretarget/core/ops/activation.h"

#include <cmath>

namespace handretarget {

namespace {
constexpr float kInvSqrt2 = 0.70710678118654752f;
constexpr float kInvSqrt2Pi = 0.39894228040143268f;
}  // namespace

// a:[n,m] -> [n,m]
Tensor gelu(const Tensor& a) {
  Matrix out = a.value().unaryExpr(
      [](float x) { return 0.5f * x * (1.0f + std::erf(x * kInvSqrt2)); });
  return Tensor::make_result("gelu", std::move(out), {a}, [](Inputs& in, const Matrix& g) {
    // d/dx x Phi(x) = Phi(x) + x phi(x); recomputed from the input instead of saving Phi.
    Matrix d = in[0].value().unaryExpr([](float x) {
      return 0.5f * (1.0f + std::erf(x * kInvSqrt2)) + x * kInvSqrt2Pi * std::exp(-0.5f * x * x);
    });
    in[0].accumulate_grad(d.cwiseProduct(g));
  });
}

}  // namespace handretarget
