#include "handretarget/core/ops/reduce.h"

#include <memory>

#include "core/cpu/dispatch.h"

namespace handretarget {

namespace {
Matrix scalar(float v) { return Matrix::Constant(1, 1, v); }

// mean over all entries of (pred - target)^2, times w[j] per column when w is given; the passes
// run on the dispatched kernels (core/cpu). Accumulated in double: a float sum over ~10^5
// squared errors loses digits the tests can see.
Tensor squared_error(const char* op, const Tensor& pred, const Tensor& target, const RowVector* w) {
  auto diff = std::make_shared<Matrix>(pred.rows(), pred.cols());
  const float inv = 1.0f / static_cast<float>(pred.shape().numel());
  auto weights = w != nullptr ? std::make_shared<RowVector>(*w) : nullptr;
  const double s = cpu::kernels().weighted_sq_diff(pred.value().data(), target.value().data(),
                                                   weights ? weights->data() : nullptr,
                                                   pred.rows(), pred.cols(), diff->data());
  return Tensor::make_result(op, scalar(static_cast<float>(s) * inv), {pred},
                             [diff, inv, weights](Inputs& in, const Matrix& g) {
                               if (!in[0].requires_grad()) return;
                               Matrix d(diff->rows(), diff->cols());
                               cpu::kernels().scale_columns(diff->data(),
                                                            weights ? weights->data() : nullptr,
                                                            2.0f * inv * g(0, 0), d.rows(),
                                                            d.cols(), d.data());
                               in[0].accumulate_grad(d);
                             });
}
}  // namespace

Tensor sum(const Tensor& a) {
  return Tensor::make_result("sum", scalar(a.value().sum()), {a}, [](Inputs& in, const Matrix& g) {
    in[0].accumulate_grad(Matrix::Constant(in[0].rows(), in[0].cols(), g(0, 0)));
  });
}

Tensor mean(const Tensor& a) {
  const float inv = 1.0f / static_cast<float>(a.shape().numel());
  return Tensor::make_result("mean", scalar(a.value().sum() * inv), {a},
                             [inv](Inputs& in, const Matrix& g) {
                               in[0].accumulate_grad(
                                   Matrix::Constant(in[0].rows(), in[0].cols(), g(0, 0) * inv));
                             });
}

Tensor mse(const Tensor& pred, const Tensor& target) {
  if (pred.shape() != target.shape()) {
    throw_shape_error("mse", "pred", pred.shape(), "target", target.shape(), "shapes must match");
  }
  return squared_error("mse", pred, target, nullptr);
}

Tensor weighted_mse(const Tensor& pred, const Tensor& target, const RowVector& w) {
  if (pred.shape() != target.shape()) {
    throw_shape_error("weighted_mse", "pred", pred.shape(), "target", target.shape(),
                      "shapes must match");
  }
  if (w.cols() != pred.cols()) {
    throw_shape_error("weighted_mse", "pred", pred.shape(), "weights", {1, w.cols()},
                      "one weight per column");
  }
  return squared_error("weighted_mse", pred, target, &w);
}

}  // namespace handretarget
