#include "handretarget/core/ops/elementwise.h"

namespace handretarget {

namespace {
// True when b is a [1,m] row broadcast over a's rows; throws unless shapes are equal or broadcastable.
bool check_binary(const char* op, const Tensor& a, const Tensor& b) {
  if (a.shape() == b.shape()) return false;
  if (b.rows() == 1 && b.cols() == a.cols()) return true;
  throw_shape_error(op, "a", a.shape(), "b", b.shape(),
                    "b must have a's shape or be a [1,cols] row with a's column count");
}
}  // namespace

Tensor add(const Tensor& a, const Tensor& b) {
  const bool bc = check_binary("add", a, b);
  Matrix out = bc ? Matrix(a.value().rowwise() + b.value().row(0)) : Matrix(a.value() + b.value());
  return Tensor::make_result("add", std::move(out), {a, b}, [bc](Inputs& in, const Matrix& g) {
    in[0].accumulate_grad(g);
    if (bc) {
      in[1].accumulate_grad(g.colwise().sum());
    } else {
      in[1].accumulate_grad(g);
    }
  });
}

Tensor sub(const Tensor& a, const Tensor& b) {
  const bool bc = check_binary("sub", a, b);
  Matrix out = bc ? Matrix(a.value().rowwise() - b.value().row(0)) : Matrix(a.value() - b.value());
  return Tensor::make_result("sub", std::move(out), {a, b}, [bc](Inputs& in, const Matrix& g) {
    in[0].accumulate_grad(g);
    if (bc) {
      in[1].accumulate_grad(-g.colwise().sum());
    } else {
      in[1].accumulate_grad(-g);
    }
  });
}

Tensor mul(const Tensor& a, const Tensor& b) {
  const bool bc = check_binary("mul", a, b);
  Matrix out;
  if (bc) {
    out = a.value().array().rowwise() * b.value().row(0).array();
  } else {
    out = a.value().cwiseProduct(b.value());
  }
  return Tensor::make_result("mul", std::move(out), {a, b}, [bc](Inputs& in, const Matrix& g) {
    if (bc) {
      in[0].accumulate_grad((g.array().rowwise() * in[1].value().row(0).array()).matrix());
      in[1].accumulate_grad(g.cwiseProduct(in[0].value()).colwise().sum());
    } else {
      in[0].accumulate_grad(g.cwiseProduct(in[1].value()));
      in[1].accumulate_grad(g.cwiseProduct(in[0].value()));
    }
  });
}

Tensor scale(const Tensor& a, float s) {
  return Tensor::make_result("scale", a.value() * s, {a},
                             [s](Inputs& in, const Matrix& g) { in[0].accumulate_grad(g * s); });
}

Tensor relu(const Tensor& a) {
  Matrix out = a.value().cwiseMax(0.0f);
  return Tensor::make_result("relu", std::move(out), {a}, [](Inputs& in, const Matrix& g) {
    in[0].accumulate_grad((in[0].value().array() > 0.0f).select(g, 0.0f).matrix());
  });
}

Tensor leaky_relu(const Tensor& a, float slope) {
  Matrix out = (a.value().array() > 0.0f).select(a.value(), a.value() * slope);
  return Tensor::make_result("leaky_relu", std::move(out), {a},
                             [slope](Inputs& in, const Matrix& g) {
                               in[0].accumulate_grad(
                                   (in[0].value().array() > 0.0f).select(g, g * slope).matrix());
                             });
}

Tensor square(const Tensor& a) {
  return Tensor::make_result("square", a.value().array().square().matrix(), {a},
                             [](Inputs& in, const Matrix& g) {
                               in[0].accumulate_grad(2.0f * g.cwiseProduct(in[0].value()));
                             });
}

}  // namespace handretarget
