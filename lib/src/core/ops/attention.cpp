#include "handretarget/core/ops/attention.h"

#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include "handretarget/core/errors.h"
#include "handretarget/core/ops/dropout.h"

namespace handretarget {

namespace {

// T = 1: each query sees one key, so its softmax weight is exactly 1 and out = v (times the
// weight's dropout multiplier). The softmax gradient over one key is exactly 0
// (dS = P (dP - rowsum(dP P)) = dP - dP), so q and k get zero gradients: the same values the
// general path computes, without B*H tiny products.
Tensor attention_single_key(const Tensor& q, const Tensor& k, const Tensor& v, Index heads,
                            const AttentionOptions& options) {
  const Index rows = v.rows(), dh = v.cols() / heads;
  std::shared_ptr<Matrix> mask;  // [B, H]: one weight per (sample, head)
  Matrix out = v.value();
  if (options.training && options.dropout > 0.0f) {
    mask = std::make_shared<Matrix>(rows, heads);
    dropout_mask(mask->data(), mask->size(), options.dropout, *options.rng);
    for (Index h = 0; h < heads; ++h) {
      out.middleCols(h * dh, dh).array().colwise() *= mask->col(h).array();
    }
  }
  return Tensor::make_result(
      "attention", std::move(out), {q, k, v}, [mask, heads, dh](Inputs& in, const Matrix& g) {
        // Zero gradients for q and k, unless they are v itself (MultiheadAttention passes v
        // for all three at T = 1, skipping the projections whose gradient would be 0).
        for (int i = 0; i < 2; ++i) {
          if (!in[i].same_node(in[2])) in[i].accumulate_grad(Matrix::Zero(g.rows(), g.cols()));
        }
        if (!mask) {
          in[2].accumulate_grad(g);
          return;
        }
        Matrix dv = g;
        for (Index h = 0; h < heads; ++h) {
          dv.middleCols(h * dh, dh).array().colwise() *= mask->col(h).array();
        }
        in[2].accumulate_grad(dv);
      });
}

}  // namespace

// q:[B*T,D] k:[B*T,D] v:[B*T,D] -> [B*T,D]
Tensor attention(const Tensor& q, const Tensor& k, const Tensor& v, Index batch, Index seq,
                 Index heads, const AttentionOptions& options) {
  if (k.shape() != q.shape()) {
    throw_shape_error("attention", "q", q.shape(), "k", k.shape(), "q, k and v must have one shape");
  }
  if (v.shape() != q.shape()) {
    throw_shape_error("attention", "q", q.shape(), "v", v.shape(), "q, k and v must have one shape");
  }
  if (batch <= 0 || seq <= 0 || q.rows() != batch * seq) {
    throw_shape_error("attention", "q", q.shape(), "[batch,seq]", {batch, seq},
                      "q.rows must equal batch * seq");
  }
  if (heads <= 0 || q.cols() % heads != 0) {
    throw_shape_error("attention", "q", q.shape(), "[heads,heads]", {heads, heads},
                      "heads must divide q.cols");
  }
  const bool drop = options.training && options.dropout > 0.0f;
  if (drop && (options.rng == nullptr || !(options.dropout < 1.0f))) {
    throw std::invalid_argument("attention: dropout " + std::to_string(options.dropout) +
                                " in training needs p < 1 and an rng");
  }
  const Index dh = q.cols() / heads;
  const float scale = 1.0f / std::sqrt(static_cast<float>(dh));
  const Index nblocks = batch * heads;
  if (seq == 1) return attention_single_key(q, k, v, heads, options);
  // Attention weights of block (b, h) are rows (b*heads + h)*seq .. +seq of probs: [B*H*T, T].
  auto probs = std::make_shared<Matrix>(nblocks * seq, seq);
  std::shared_ptr<Matrix> mask;  // dropout multipliers (0 or 1/(1-p)) on the weights
  if (drop) {
    mask = std::make_shared<Matrix>(nblocks * seq, seq);
    dropout_mask(mask->data(), mask->size(), options.dropout, *options.rng);
  }
  Matrix out(q.rows(), q.cols());
  Matrix s(seq, seq);
  for (Index b = 0; b < batch; ++b) {
    for (Index h = 0; h < heads; ++h) {
      const auto qb = q.value().block(b * seq, h * dh, seq, dh);
      const auto kb = k.value().block(b * seq, h * dh, seq, dh);
      const auto vb = v.value().block(b * seq, h * dh, seq, dh);
      s.noalias() = (qb * kb.transpose()) * scale;
      if (options.causal) {
        for (Index i = 0; i < seq; ++i) {
          s.row(i).tail(seq - 1 - i).setConstant(-std::numeric_limits<float>::infinity());
        }
      }
      auto p = probs->middleRows((b * heads + h) * seq, seq);
      p = (s.colwise() - s.rowwise().maxCoeff()).array().exp().matrix();
      p.array().colwise() /= p.rowwise().sum().array();
      if (drop) {
        out.block(b * seq, h * dh, seq, dh).noalias() =
            p.cwiseProduct(mask->middleRows((b * heads + h) * seq, seq)) * vb;
      } else {
        out.block(b * seq, h * dh, seq, dh).noalias() = p * vb;
      }
    }
  }
  return Tensor::make_result(
      "attention", std::move(out), {q, k, v},
      [probs, mask, batch, seq, heads, dh, scale](Inputs& in, const Matrix& g) {
        const Matrix& qv = in[0].value();
        const Matrix& kv = in[1].value();
        const Matrix& vv = in[2].value();
        const bool need_qk = in[0].requires_grad() || in[1].requires_grad();
        Matrix dq = Matrix::Zero(qv.rows(), qv.cols());
        Matrix dk = Matrix::Zero(qv.rows(), qv.cols());
        Matrix dv = Matrix::Zero(qv.rows(), qv.cols());
        Matrix pd(seq, seq), dp(seq, seq);
        for (Index b = 0; b < batch; ++b) {
          for (Index h = 0; h < heads; ++h) {
            const Index r0 = (b * heads + h) * seq;
            const auto p = probs->middleRows(r0, seq);
            const auto gb = g.block(b * seq, h * dh, seq, dh);
            if (mask) {
              pd = p.cwiseProduct(mask->middleRows(r0, seq));
            } else {
              pd = p;
            }
            dv.block(b * seq, h * dh, seq, dh).noalias() = pd.transpose() * gb;
            if (!need_qk) continue;
            dp.noalias() = gb * vv.block(b * seq, h * dh, seq, dh).transpose();
            if (mask) dp.array() *= mask->middleRows(r0, seq).array();
            // Softmax backward per row: dS = P * (dP - rowsum(dP * P)); masked entries have P = 0.
            dp.colwise() -= dp.cwiseProduct(p).rowwise().sum();
            dp.array() *= p.array();
            dq.block(b * seq, h * dh, seq, dh).noalias() =
                (dp * kv.block(b * seq, h * dh, seq, dh)) * scale;
            dk.block(b * seq, h * dh, seq, dh).noalias() =
                (dp.transpose() * qv.block(b * seq, h * dh, seq, dh)) * scale;
          }
        }
        in[0].accumulate_grad(dq);
        in[1].accumulate_grad(dk);
        in[2].accumulate_grad(dv);
      });
}

}  // namespace handretarget
