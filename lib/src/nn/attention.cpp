#include "handretarget/nn/attention.h"

#include <cmath>
#include <string>
#include <vector>

#include "handretarget/core/errors.h"
#include "handretarget/core/ops/attention.h"
#include "handretarget/core/ops/matmul.h"
#include "handretarget/nn/init.h"

namespace handretarget {

namespace {
const MultiheadAttentionOptions& checked(const MultiheadAttentionOptions& o) {
  if (o.d_model <= 0 || o.heads <= 0 || o.d_model % o.heads != 0) {
    throw ConfigError("MultiheadAttention: heads (" + std::to_string(o.heads) +
                      ") must be positive and divide d_model (" + std::to_string(o.d_model) + ")");
  }
  if (!(o.dropout >= 0.0f && o.dropout < 1.0f)) {
    throw ConfigError("MultiheadAttention: dropout must be in [0, 1), got " +
                      std::to_string(o.dropout));
  }
  return o;
}
}  // namespace

MultiheadAttention::MultiheadAttention(const MultiheadAttentionOptions& options, Rng& rng)
    : options_(checked(options)),
      rng_(options.seed),
      out_proj_(LinearOptions{options.d_model, options.d_model, true}, rng) {
  const Index d = options.d_model;
  // torch draws xavier_uniform over the stacked [3D, D] in_proj: fan_in = D, fan_out = 3D.
  const float bound = std::sqrt(6.0f / static_cast<float>(d + 3 * d));
  wq_ = register_parameter("wq", Tensor(uniform_matrix(d, d, bound, rng)));
  wk_ = register_parameter("wk", Tensor(uniform_matrix(d, d, bound, rng)));
  wv_ = register_parameter("wv", Tensor(uniform_matrix(d, d, bound, rng)));
  bq_ = register_parameter("bq", Tensor::zeros(1, d));
  bk_ = register_parameter("bk", Tensor::zeros(1, d));
  bv_ = register_parameter("bv", Tensor::zeros(1, d));
  out_proj_.bias().mutable_value().setZero();
  // Allocated zero gradients: see forward() at T = 1.
  for (const Tensor* t : {&wq_, &wk_, &bq_, &bk_}) t->grad();
  register_module("out_proj", out_proj_);
}

double MultiheadAttention::parameter_count(const MultiheadAttentionOptions& o) {
  const LinearOptions projection{o.d_model, o.d_model, true};
  return 4 * Linear::parameter_count(projection);  // q, k, v (as wq/bq, ...) and out_proj
}

Tensor MultiheadAttention::forward(const Tensor& x, Index batch, Index seq) {
  if (x.cols() != options_.d_model) {
    throw_shape_error("MultiheadAttention", "x", x.shape(), "wq", wq_.shape(),
                      "x.cols must equal d_model");
  }
  const AttentionOptions ao{.dropout = options_.dropout, .training = is_training(), .rng = &rng_};
  const Tensor v = linear(x, wv_, bv_);
  if (seq == 1) {
    // One key per query: the softmax weight is 1 whatever q and k are, so their projections
    // cannot change the output and their gradients are exactly 0 (core/ops/attention.h). The
    // parameters keep a (zero) gradient from the constructor, so Adam still applies weight
    // decay to them, as torch does to those rows of in_proj_weight.
    return out_proj_.forward(attention(v, v, v, batch, seq, options_.heads, ao));
  }
  const Tensor q = linear(x, wq_, bq_);
  const Tensor k = linear(x, wk_, bk_);
  const Tensor o = attention(q, k, v, batch, seq, options_.heads, ao);
  return out_proj_.forward(o);
}

OnnxValue MultiheadAttention::lower_onnx(const OnnxValue& x, Index seq) const {
  OnnxGraph& g = x.graph();
  const Index d = options_.d_model, h = options_.heads, dh = d / h;
  auto project = [&](const char* name, const Tensor& w, const Tensor& b) {
    OnnxGraph::Scope s(g, name);
    return x.matmul(g.add_matrix("weight_t", w.value(), true)) +
           g.add_floats("bias", {d}, std::vector<float>(b.value().data(), b.value().data() + d));
  };
  const OnnxValue v = project("v", wv_, bv_);
  if (seq == 1) {
    OnnxGraph::Scope s(g, "out_proj");
    return out_proj_.lower_onnx(v);
  }
  const std::vector<std::int64_t> split = {0, seq, h, dh};
  const OnnxValue q = project("q", wq_, bq_).reshape(split).transpose({0, 2, 1, 3});  // [N,h,T,dh]
  const OnnxValue kt = project("k", wk_, bk_).reshape(split).transpose({0, 2, 3, 1});  // [N,h,dh,T]
  const OnnxValue vh = v.reshape(split).transpose({0, 2, 1, 3});
  const float scale = 1.0f / std::sqrt(static_cast<float>(dh));
  const OnnxValue p = g.op("Softmax", {q.matmul(kt) * scale}, {OnnxAttribute::of_int("axis", -1)});
  const OnnxValue o = p.matmul(vh).transpose({0, 2, 1, 3}).reshape({0, seq, d});
  OnnxGraph::Scope s(g, "out_proj");
  return out_proj_.lower_onnx(o);
}

PlanValue MultiheadAttention::lower_plan(PlanBuilder& b, const PlanValue& x, Index queries,
                                         const PlanDense& out) const {
  if (x.rows() == 1) {
    const Matrix& wo = out_proj_.weight().value();
    const Matrix w = wo * wv_.value();
    const Matrix bias = bv_.value() * wo.transpose() + out_proj_.bias().value();
    return b.dense(x, w, bias, out);
  }
  const PlanValue k = b.dense(x, wk_.value(), bk_.value());
  const PlanValue v = b.dense(x, wv_.value(), bv_.value());
  const PlanValue q = b.dense(x.last_rows(queries), wq_.value(), bq_.value());
  return out_proj_.lower_plan(b, b.attention(q, k, v, options_.heads), out);
}

}  // namespace handretarget
