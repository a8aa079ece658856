// Multi-head self-attention with torch.nn.MultiheadAttention's parameters and initialisation.
//
// Sequences are [B*T, D] with row b*T + t. Parameters (ours -> torch state_dict key):
//   wq, wk, wv [D,D]  -> in_proj_weight [3D,D] rows 0..D-1, D..2D-1, 2D..3D-1
//   bq, bk, bv [1,D]  -> in_proj_bias [3D], entries in the same three chunks
//   out_proj.weight [D,D], out_proj.bias [1,D] -> out_proj.weight, out_proj.bias
// Init as torch: xavier_uniform over the whole [3D,D] in_proj (bound sqrt(6/(D + 3D))), zero
// in_proj and out_proj biases, nn.Linear's default for out_proj.weight. ConfigError if heads
// does not divide d_model.
#pragma once

#include <cstdint>

#include "handretarget/core/random.h"
#include "handretarget/nn/linear.h"
#include "handretarget/nn/module.h"

namespace handretarget {

struct MultiheadAttentionOptions {
  Index d_model = 128;
  Index heads = 4;
  float dropout = 0.0f;     // on the attention weights, in training mode only
  std::uint64_t seed = 0;   // seeds the dropout masks
};

class MultiheadAttention : public Module {
 public:
  MultiheadAttention(const MultiheadAttentionOptions& options, Rng& rng);
  // wq, wk, wv and their biases, and out_proj.
  static double parameter_count(const MultiheadAttentionOptions& options);
  using Module::parameter_count;  // the built module's count, beside the one from options
  // x:[B*T,D] -> [B*T,D]   self-attention within each sample (rows b*T .. b*T+T-1)
  Tensor forward(const Tensor& x, Index batch, Index seq);
  // x:[N, seq, D] -> [N, seq, D] (eval mode). seq = 1: out_proj(V x) (softmax over one key is
  // exactly 1, as in forward); otherwise per head softmax(q k^T / sqrt(D/heads)) v with
  // Reshape [0, seq, heads, D/heads] and Transpose to [N, heads, seq, D/heads].
  OnnxValue lower_onnx(const OnnxValue& x, Index seq) const;
  // x:[m, D], one sample's m frames -> [queries, D]: the output for x's last `queries` rows
  // attending over all m, eval mode, with out's residual (and activation) fused into out_proj.
  // m = 1: out_proj(V x) folded into one dense layer W = Wo Wv, b = Wo bv + bo (softmax over one
  // key is 1, so Q and K cannot change anything).
  PlanValue lower_plan(PlanBuilder& b, const PlanValue& x, Index queries, const PlanDense& out = {}) const;

  const Tensor& wq() const { return wq_; }
  const Tensor& wk() const { return wk_; }
  const Tensor& wv() const { return wv_; }
  const Tensor& bq() const { return bq_; }
  const Tensor& bk() const { return bk_; }
  const Tensor& bv() const { return bv_; }
  const Linear& out_proj() const { return out_proj_; }
  const MultiheadAttentionOptions& options() const { return options_; }

 private:
  MultiheadAttentionOptions options_;
  Rng rng_;
  Tensor wq_, wk_, wv_, bq_, bk_, bv_;
  Linear out_proj_;
};

}  // namespace handretarget
