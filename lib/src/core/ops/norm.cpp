#include "handretarget/core/ops/norm.h"

#include <cmath>
#include <memory>
#include <string>

#include "handretarget/core/errors.h"

namespace handretarget {

Tensor batch_norm(const Tensor& x, const Tensor& gamma, const Tensor& beta, Matrix& running_mean,
                  Matrix& running_var, bool training, float momentum, float eps) {
  const Index n = x.rows();
  const Index c = x.cols();
  if (gamma.rows() != 1 || gamma.cols() != c) {
    throw_shape_error("batch_norm", "x", x.shape(), "gamma", gamma.shape(), "gamma must be [1,c]");
  }
  if (beta.rows() != 1 || beta.cols() != c) {
    throw_shape_error("batch_norm", "x", x.shape(), "beta", beta.shape(), "beta must be [1,c]");
  }
  if (running_mean.rows() != 1 || running_mean.cols() != c || running_var.rows() != 1 ||
      running_var.cols() != c) {
    throw_shape_error("batch_norm", "x", x.shape(), "running_mean", {running_mean.rows(), running_mean.cols()},
                      "running stats must be [1,c]");
  }
  RowVector mu;
  RowVector var;
  if (training) {
    if (n < 2) {
      throw ShapeError("batch_norm: training needs at least 2 rows per batch, got " +
                       std::to_string(n) + " (as PyTorch's BatchNorm1d)");
    }
    mu = x.value().colwise().mean();
    var = (x.value().rowwise() - mu).array().square().colwise().mean().matrix();
    const float unbias = static_cast<float>(n) / static_cast<float>(n - 1);
    running_mean.row(0) = (1.0f - momentum) * running_mean.row(0) + momentum * mu;
    running_var.row(0) = (1.0f - momentum) * running_var.row(0) + (momentum * unbias) * var;
  } else {
    mu = running_mean.row(0);
    var = running_var.row(0);
  }
  auto rstd = std::make_shared<RowVector>((var.array() + eps).rsqrt().matrix());
  auto xhat = std::make_shared<Matrix>(
      ((x.value().rowwise() - mu).array().rowwise() * rstd->array()).matrix());
  Matrix out = (xhat->array().rowwise() * gamma.value().row(0).array()).rowwise() +
               beta.value().row(0).array();
  return Tensor::make_result(
      "batch_norm", std::move(out), {x, gamma, beta},
      [xhat, rstd, training](Inputs& in, const Matrix& g) {
        const Matrix& gam = in[1].value();
        if (in[1].requires_grad()) in[1].accumulate_grad(g.cwiseProduct(*xhat).colwise().sum());
        if (in[2].requires_grad()) in[2].accumulate_grad(g.colwise().sum());
        if (!in[0].requires_grad()) return;
        Matrix dxhat = g.array().rowwise() * gam.row(0).array();
        if (training) {
          // dx = rstd/N * (N dxhat - sum(dxhat) - xhat * sum(dxhat * xhat)), the batch statistics'
          // own dependence on x included.
          const float inv_n = 1.0f / static_cast<float>(g.rows());
          const RowVector s1 = dxhat.colwise().sum();
          const RowVector s2 = dxhat.cwiseProduct(*xhat).colwise().sum();
          Matrix dx = dxhat - (xhat->array().rowwise() * (s2 * inv_n).array()).matrix();
          dx.rowwise() -= s1 * inv_n;
          in[0].accumulate_grad((dx.array().rowwise() * rstd->array()).matrix());
        } else {
          in[0].accumulate_grad((dxhat.array().rowwise() * rstd->array()).matrix());
        }
      });
}

// x:[n,c] gamma:[1,c] beta:[1,c] -> [n,c]
Tensor layer_norm(const Tensor& x, const Tensor& gamma, const Tensor& beta, float eps) {
  const Index c = x.cols();
  if (gamma.rows() != 1 || gamma.cols() != c) {
    throw_shape_error("layer_norm", "x", x.shape(), "gamma", gamma.shape(), "gamma must be [1,c]");
  }
  if (beta.rows() != 1 || beta.cols() != c) {
    throw_shape_error("layer_norm", "x", x.shape(), "beta", beta.shape(), "beta must be [1,c]");
  }
  if (c == 0) throw ShapeError("layer_norm: x is " + x.shape().str() + "; needs at least one column");
  const Eigen::VectorXf mu = x.value().rowwise().mean();
  auto xhat = std::make_shared<Matrix>(x.value().colwise() - mu);
  // Per-row 1/sqrt(var + eps), kept for backward with the normalised input.
  auto rstd = std::make_shared<Eigen::VectorXf>(
      (xhat->array().square().rowwise().mean() + eps).rsqrt().matrix());
  xhat->array().colwise() *= rstd->array();
  Matrix out = (xhat->array().rowwise() * gamma.value().row(0).array()).rowwise() +
               beta.value().row(0).array();
  return Tensor::make_result(
      "layer_norm", std::move(out), {x, gamma, beta}, [xhat, rstd](Inputs& in, const Matrix& g) {
        if (in[1].requires_grad()) in[1].accumulate_grad(g.cwiseProduct(*xhat).colwise().sum());
        if (in[2].requires_grad()) in[2].accumulate_grad(g.colwise().sum());
        if (!in[0].requires_grad()) return;
        // dx = rstd * (dxhat - mean(dxhat) - xhat * mean(dxhat * xhat)), means over the row.
        Matrix dx = g.array().rowwise() * in[1].value().row(0).array();
        const Eigen::VectorXf m1 = dx.rowwise().mean();
        const Eigen::VectorXf m2 = dx.cwiseProduct(*xhat).rowwise().mean();
        dx -= (xhat->array().colwise() * m2.array()).matrix();
        dx.colwise() -= m1;
        dx.array().colwise() *= rstd->array();
        in[0].accumulate_grad(dx);
      });
}

}  // namespace handretarget
