#include "handretarget/core/ops/norm.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include "core/cpu/dispatch.h"
#include "handretarget/core/errors.h"
#include "handretarget/core/parallel.h"

namespace handretarget {

namespace {
// BatchNorm's column split: parts of 16 columns (one AVX-512 register) for large blocks; a
// block below kMinSplitFloats runs whole on the caller: at the vector kernels' speed a training
// batch's BatchNorm ([64, 512]: a few microseconds) is shorter than what a parallel region costs
// when the worker has lost its core on a busy machine.
constexpr long kMinSplitFloats = 1L << 17;
long column_align(long n, long c) { return n * c >= kMinSplitFloats ? 16 : std::max(c, 1L); }
}  // namespace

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
  // scope's threads; each column's arithmetic is the same whatever the split. The loops over
  // the batch run on the dispatched kernels (core/cpu); the per-column bookkeeping stays here.
  auto rstd = std::make_shared<RowVector>(c);
  auto xhat = std::make_shared<Matrix>(n, c);
  Matrix out(n, c);
  const float unbias = static_cast<float>(n) / static_cast<float>(n > 1 ? n - 1 : 1);
  RowVector mean(c), var(c);
  parallel_ranges(c, column_align(n, c), [&](long c0, long c1) {
    const long w = c1 - c0;
    const cpu::KernelTable& kt = cpu::kernels();
    if (training) {
      kt.column_mean_var(x.value().data() + c0, n, w, c, mean.data() + c0, var.data() + c0);
      auto rm = running_mean.row(0).segment(c0, w);
      auto rv = running_var.row(0).segment(c0, w);
      rm = (1.0f - momentum) * rm + momentum * mean.segment(c0, w);
      rv = (1.0f - momentum) * rv + (momentum * unbias) * var.segment(c0, w);
    } else {
      mean.segment(c0, w) = running_mean.row(0).segment(c0, w);
      var.segment(c0, w) = running_var.row(0).segment(c0, w);
    }
    // Correctly rounded 1 / sqrt, the same in every build (Eigen's rsqrt is an approximation
    // with a Newton step whose last bits depend on the build's instruction set).
    for (long j = c0; j < c1; ++j) (*rstd)(j) = 1.0f / std::sqrt(var(j) + eps);
    kt.batch_norm_apply(x.value().data() + c0, n, w, c, mean.data() + c0, rstd->data() + c0,
                        gamma.value().data() + c0, beta.value().data() + c0, xhat->data() + c0,
                        out.data() + c0);
  });
  return Tensor::make_result(
      "batch_norm", std::move(out), {x, gamma, beta},
      [xhat, rstd, training](Inputs& in, const Matrix& g) {
        const Index rows = g.rows(), cols = g.cols();
        const bool need_x = in[0].requires_grad();
        RowVector dgamma(in[1].requires_grad() ? cols : 0), dbeta(in[2].requires_grad() ? cols : 0);
        Matrix dx(need_x ? rows : 0, need_x ? cols : 0);
        parallel_ranges(cols, column_align(rows, cols), [&](long c0, long c1) {
          // dx = rstd/N * (N dxhat - sum(dxhat) - xhat * sum(dxhat * xhat)) in training, the
          // batch statistics' own dependence on x included; rstd dxhat in eval.
          cpu::kernels().batch_norm_backward(
              g.data() + c0, xhat->data() + c0, rows, c1 - c0, cols, in[1].value().data() + c0,
              rstd->data() + c0, training, dgamma.size() > 0 ? dgamma.data() + c0 : nullptr,
              dbeta.size() > 0 ? dbeta.data() + c0 : nullptr, need_x ? dx.data() + c0 : nullptr);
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
  // Rows are independent and short (d_model floats); the dispatched kernels (core/cpu) do the
  // passes over them.
  const Index n = x.rows();
  auto xhat = std::make_shared<Matrix>(n, c);
  // Per-row 1/sqrt(var + eps), kept for backward with the normalised input.
  auto rstd = std::make_shared<Eigen::VectorXf>(n);
  Matrix out(n, c);
  cpu::kernels().layer_norm_forward(x.value().data(), n, c, gamma.value().data(),
                                    beta.value().data(), eps, xhat->data(), rstd->data(),
                                    out.data());
  return Tensor::make_result(
      "layer_norm", std::move(out), {x, gamma, beta}, [xhat, rstd](Inputs& in, const Matrix& g) {
        const Index rows = g.rows(), cols = g.cols();
        const bool need_x = in[0].requires_grad();
        RowVector dgamma(in[1].requires_grad() ? cols : 0), dbeta(in[2].requires_grad() ? cols : 0);
        Matrix dx(need_x ? rows : 0, need_x ? cols : 0);
        // dx = rstd * (dxhat - mean(dxhat) - xhat * mean(dxhat * xhat)), means over the row.
        cpu::kernels().layer_norm_backward(
            g.data(), xhat->data(), rstd->data(), rows, cols, in[1].value().data(),
            dgamma.size() > 0 ? dgamma.data() : nullptr, dbeta.size() > 0 ? dbeta.data() : nullptr,
            need_x ? dx.data() : nullptr);
        if (dgamma.size() > 0) in[1].accumulate_grad(dgamma);
        if (dbeta.size() > 0) in[2].accumulate_grad(dbeta);
        if (need_x) in[0].accumulate_grad(dx);
      });
}

}  // namespace handretarget
