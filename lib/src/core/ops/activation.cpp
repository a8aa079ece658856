#include "handretarget/core/ops/activation.h"

#include <cmath>

#include "core/cpu/dispatch.h"
#include "handretarget/core/parallel.h"

namespace handretarget {

namespace {
constexpr float kInvSqrt2 = 0.70710678118654752f;
}  // namespace

// a:[n,m] -> [n,m]
Tensor gelu(const Tensor& a) {
  // Eigen's float erf (a vectorised rational approximation, a few ulp; the one TensorFlow and
  // XLA use, ~10x faster than std::erf), written out in the dispatched kernels (core/cpu) as the
  // inference plans use it. Rows split over the scope's threads (the feed-forward's [batch, 512]
  // hidden layer is the large one).
  const Matrix& x = a.value();
  Matrix out(x.rows(), x.cols());
  const long cols = x.cols();
  parallel_ranges(x.rows(), 8, [&](long r0, long r1) {
    cpu::kernels().gelu(x.data() + r0 * cols, out.data() + r0 * cols, (r1 - r0) * cols);
  });
  return Tensor::make_result("gelu", std::move(out), {a}, [](Inputs& in, const Matrix& g) {
    // d/dx x Phi(x) = Phi(x) + x phi(x); recomputed from the input instead of saving Phi.
    const Matrix& xv = in[0].value();
    Matrix d(g.rows(), g.cols());
    const long gc = g.cols();
    parallel_ranges(g.rows(), 8, [&](long r0, long r1) {
      cpu::kernels().gelu_backward(xv.data() + r0 * gc, g.data() + r0 * gc, d.data() + r0 * gc,
                                   (r1 - r0) * gc);
    });
    in[0].accumulate_grad(d);
  });
}

OnnxValue lower_gelu_onnx(const OnnxValue& x) {
  OnnxGraph::Scope scope(x.graph(), "gelu");
  return (x * 0.5f) * ((x * kInvSqrt2).unary("Erf") + 1.0f);
}

}  // namespace handretarget
