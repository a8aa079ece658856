#include "handretarget/core/ops/norm.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "core/cpu/dispatch.h"
#include "handretarget/core/data_parallel.h"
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

// On a shard of a data-parallel step (core/data_parallel.h): the whole batch's column mean and
// biased variance from every shard's own (the kernel's two passes over the shard's rows),
// combined in shard order by Chan et al.'s pairwise update, in double. One exchange per
// BatchNorm instead of two (a shared mean, then the shared squared deviations).
void whole_batch_mean_var(const detail::ShardInfo& shard, const float* x, long n, long c,
                          float* mean, float* var) {
  std::vector<float> mine(static_cast<std::size_t>(2 * c));
  cpu::kernels().column_mean_var(x, n, c, c, mine.data(), mine.data() + c);
  const float* const* all = detail::shard_all_gather(mine.data(), 2 * c);
  for (long j = 0; j < c; ++j) {
    double count = 0.0, m = 0.0, m2 = 0.0;
    for (int s = 0; s < shard.count; ++s) {
      const auto [b, e] = detail::split_range(shard.total, 1, shard.count, s);
      const double ns = static_cast<double>(e - b);
      const double ms = all[s][j], m2s = static_cast<double>(all[s][c + j]) * ns;
      const double total = count + ns, delta = ms - m;
      m += delta * ns / total;
      m2 += m2s + delta * delta * count * ns / total;
      count = total;
    }
    mean[j] = static_cast<float>(m);
    var[j] = static_cast<float>(m2 / count);
  }
}

// Backward of a training BatchNorm on a shard: dgamma and dbeta of the shard's own rows (the
// step adds the shards' up), and dx with the whole batch's sums of g gamma and g gamma xhat,
// exchanged between the shards: dx = rstd (g gamma - xhat sum(g gamma xhat) / N - sum(g gamma) / N).
void batch_norm_backward_sharded(Inputs& in, const Matrix& g, const Matrix& xhat,
                                 const RowVector& rstd, Index batch_rows) {
  const Index rows = g.rows(), cols = g.cols();
  RowVector sums(2 * cols);  // colsum(g xhat), then colsum(g): this shard's dgamma and dbeta
  cpu::kernels().batch_norm_backward(g.data(), xhat.data(), rows, cols, cols, in[1].value().data(),
                                     rstd.data(), true, sums.data(), sums.data() + cols, nullptr);
  if (in[0].requires_grad()) {
    const detail::ShardInfo& shard = *detail::current_shard();
    const float* const* all = detail::shard_all_gather(sums.data(), 2 * cols);
    RowVector total = RowVector::Zero(2 * cols);
    for (int s = 0; s < shard.count; ++s) total += Eigen::Map<const RowVector>(all[s], 2 * cols);
    const float inv_n = 1.0f / static_cast<float>(batch_rows);
    const auto gamma = in[1].value().row(0).array();
    const RowVector s_gx = (total.head(cols).array() * gamma * inv_n).matrix();
    const RowVector s_g = (total.tail(cols).array() * gamma * inv_n).matrix();
    Matrix dx(rows, cols);
    dx.array() = ((g.array().rowwise() * gamma - xhat.array().rowwise() * s_gx.array()).rowwise() -
                  s_g.array())
                     .rowwise() *
                 rstd.array();
    in[0].accumulate_grad(dx);
  }
  if (in[1].requires_grad()) in[1].accumulate_grad(sums.head(cols));
  if (in[2].requires_grad()) in[2].accumulate_grad(sums.tail(cols));
}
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
  // On a data-parallel shard the statistics are the whole batch's (exchanged between shards).
  const detail::ShardInfo* shard = training ? detail::current_shard() : nullptr;
  const Index batch_rows = shard != nullptr ? shard->total : n;
  if (training && batch_rows < 2) {
    throw ShapeError("batch_norm: training needs at least 2 rows per batch, got " +
                     std::to_string(batch_rows) + " (as PyTorch's BatchNorm1d)");
  }
  // Every statistic is per feature column, so forward and backward split by columns over the
  // scope's threads; each column's arithmetic is the same whatever the split. The loops over
  // the batch run on the dispatched kernels (core/cpu); the per-column bookkeeping stays here.
  auto rstd = std::make_shared<RowVector>(c);
  auto xhat = std::make_shared<Matrix>(n, c);
  Matrix out(n, c);
  const float unbias =
      static_cast<float>(batch_rows) / static_cast<float>(batch_rows > 1 ? batch_rows - 1 : 1);
  RowVector mean(c), var(c);
  if (shard != nullptr) whole_batch_mean_var(*shard, x.value().data(), n, c, mean.data(), var.data());
  parallel_ranges(c, column_align(n, c), [&](long c0, long c1) {
    const long w = c1 - c0;
    const cpu::KernelTable& kt = cpu::kernels();
    if (training) {
      if (shard == nullptr) {
        kt.column_mean_var(x.value().data() + c0, n, w, c, mean.data() + c0, var.data() + c0);
      }
      // Once per step: by shard 0 when sharded.
      if (shard == nullptr || shard->index == 0) {
        auto rm = running_mean.row(0).segment(c0, w);
        auto rv = running_var.row(0).segment(c0, w);
        rm = (1.0f - momentum) * rm + momentum * mean.segment(c0, w);
        rv = (1.0f - momentum) * rv + (momentum * unbias) * var.segment(c0, w);
      }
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
      [xhat, rstd, training, sharded = shard != nullptr, batch_rows](Inputs& in, const Matrix& g) {
        const Index rows = g.rows(), cols = g.cols();
        const bool need_x = in[0].requires_grad();
        if (sharded) {
          batch_norm_backward_sharded(in, g, *xhat, *rstd, batch_rows);
          return;
        }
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
