#include "handretarget/core/ops/norm.h"

#include <cmath>
#include <memory>
#include <string>

#include "handretarget/core/errors.h"
#include "handretarget/core/parallel.h"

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
  if (training && n < 2) {
    throw ShapeError("batch_norm: training needs at least 2 rows per batch, got " + std::to_string(n) +
                     " (as PyTorch's BatchNorm1d)");
  }
  // Every statistic is per feature column, so forward and backward split by columns over the
  // scope's threads; each column's arithmetic is the same whatever the split.
  auto rstd = std::make_shared<RowVector>(c);
  auto xhat = std::make_shared<Matrix>(n, c);
  Matrix out(n, c);
  const float unbias = static_cast<float>(n) / static_cast<float>(n > 1 ? n - 1 : 1);
  parallel_ranges(c, 16, [&](long c0, long c1) {
    const long w = c1 - c0;
    const auto xs = x.value().middleCols(c0, w);
    RowVector mu, var;
    if (training) {
      mu = xs.colwise().mean();
      var = (xs.rowwise() - mu).array().square().colwise().mean().matrix();
      auto rm = running_mean.row(0).segment(c0, w);
      auto rv = running_var.row(0).segment(c0, w);
      rm = (1.0f - momentum) * rm + momentum * mu;
      rv = (1.0f - momentum) * rv + (momentum * unbias) * var;
    } else {
      mu = running_mean.row(0).segment(c0, w);
      var = running_var.row(0).segment(c0, w);
    }
    auto rs = rstd->segment(c0, w);
    rs = (var.array() + eps).rsqrt().matrix();
    auto xh = xhat->middleCols(c0, w);
    xh = ((xs.rowwise() - mu).array().rowwise() * rs.array()).matrix();
    out.middleCols(c0, w) = ((xh.array().rowwise() * gamma.value().row(0).segment(c0, w).array()).rowwise() +
                             beta.value().row(0).segment(c0, w).array())
                                .matrix();
  });
  return Tensor::make_result(
      "batch_norm", std::move(out), {x, gamma, beta},
      [xhat, rstd, training](Inputs& in, const Matrix& g) {
        const Index rows = g.rows(), cols = g.cols();
        const bool need_x = in[0].requires_grad();
        RowVector dgamma(in[1].requires_grad() ? cols : 0), dbeta(in[2].requires_grad() ? cols : 0);
        Matrix dx(need_x ? rows : 0, need_x ? cols : 0);
        const float inv_n = 1.0f / static_cast<float>(rows);
        parallel_ranges(cols, 16, [&](long c0, long c1) {
          const long w = c1 - c0;
          const auto gs = g.middleCols(c0, w);
          const auto xh = xhat->middleCols(c0, w);
          if (dgamma.size() > 0) dgamma.segment(c0, w) = gs.cwiseProduct(xh).colwise().sum();
          if (dbeta.size() > 0) dbeta.segment(c0, w) = gs.colwise().sum();
          if (!need_x) return;
          const auto gam = in[1].value().row(0).segment(c0, w);
          const auto rs = rstd->segment(c0, w);
          auto d = dx.middleCols(c0, w);
          d = (gs.array().rowwise() * gam.array()).matrix();  // dxhat
          if (training) {
            // dx = rstd/N * (N dxhat - sum(dxhat) - xhat * sum(dxhat * xhat)), the batch
            // statistics' own dependence on x included.
            const RowVector s1 = d.colwise().sum();
            const RowVector s2 = d.cwiseProduct(xh).colwise().sum();
            d -= (xh.array().rowwise() * (s2 * inv_n).array()).matrix();
            d.rowwise() -= s1 * inv_n;
          }
          d.array().rowwise() *= rs.array();
        });
        if (dgamma.size() > 0) in[1].accumulate_grad(dgamma);
        if (dbeta.size() > 0) in[2].accumulate_grad(dbeta);
        if (need_x) in[0].accumulate_grad(dx);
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
