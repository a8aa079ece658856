#include "handretarget/core/ops/reduce.h"

namespace handretarget {

namespace {
Matrix scalar(float v) { return Matrix::Constant(1, 1, v); }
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
  auto diff = std::make_shared<Matrix>(pred.value() - target.value());
  const float inv = 1.0f / static_cast<float>(pred.shape().numel());
  // Accumulate in double: a float sum over ~10^5 squared errors loses digits the tests can see.
  const double s = diff->cast<double>().squaredNorm();
  return Tensor::make_result("mse", scalar(static_cast<float>(s) * inv), {pred},
                             [diff, inv](Inputs& in, const Matrix& g) {
                               in[0].accumulate_grad(*diff * (2.0f * inv * g(0, 0)));
                             });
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
  auto diff = std::make_shared<Matrix>(pred.value() - target.value());
  const float inv = 1.0f / static_cast<float>(pred.shape().numel());
  const double s =
      (diff->array().square().rowwise() * w.array()).cast<double>().sum();
  return Tensor::make_result(
      "weighted_mse", scalar(static_cast<float>(s) * inv), {pred},
      [diff, inv, w](Inputs& in, const Matrix& g) {
        in[0].accumulate_grad(
            (diff->array().rowwise() * w.array() * (2.0f * inv * g(0, 0))).matrix());
      });
}

}  // namespace handretarget
