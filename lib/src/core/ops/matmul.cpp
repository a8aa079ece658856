#include "handretarget/core/ops/matmul.h"

namespace handretarget {

// a:[n,k] b:[k,m] -> [n,m]
Tensor matmul(const Tensor& a, const Tensor& b) {
  if (a.cols() != b.rows()) {
    throw_shape_error("matmul", "a", a.shape(), "b", b.shape(), "a.cols must equal b.rows");
  }
  Matrix out(a.rows(), b.cols());
  out.noalias() = a.value() * b.value();
  return Tensor::make_result("matmul", std::move(out), {a, b}, [](Inputs& in, const Matrix& g) {
    if (in[0].requires_grad()) in[0].accumulate_grad(g * in[1].value().transpose());
    if (in[1].requires_grad()) in[1].accumulate_grad(in[0].value().transpose() * g);
  });
}

// x:[n,in] w:[out,in] b:[1,out] -> [n,out]
Tensor linear(const Tensor& x, const Tensor& w, const Tensor& b) {
  if (x.cols() != w.cols()) {
    throw_shape_error("linear", "x", x.shape(), "weight", w.shape(),
                      "x.cols must equal weight.cols (weight is [out,in])");
  }
  if (b.defined() && (b.rows() != 1 || b.cols() != w.rows())) {
    throw_shape_error("linear", "weight", w.shape(), "bias", b.shape(), "bias must be [1,out]");
  }
  Matrix out(x.rows(), w.rows());
  out.noalias() = x.value() * w.value().transpose();
  if (b.defined()) out.rowwise() += b.value().row(0);
  Inputs inputs{x, w};
  if (b.defined()) inputs.push_back(b);
  return Tensor::make_result("linear", std::move(out), std::move(inputs),
                             [](Inputs& in, const Matrix& g) {
                               if (in[0].requires_grad()) in[0].accumulate_grad(g * in[1].value());
                               if (in[1].requires_grad()) {
                                 in[1].accumulate_grad(g.transpose() * in[0].value());
                               }
                               if (in.size() > 2) in[2].accumulate_grad(g.colwise().sum());
                             });
}

}  // namespace handretarget
