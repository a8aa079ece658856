// Post-norm Transformer encoder layer, as torch.nn.TransformerEncoderLayer(d_model, heads, ff,
// dropout, activation="gelu", batch_first=True) with norm_first=False:
//   x = norm1(x + dropout1(self_attn(x)))
//   x = norm2(x + dropout2(linear2(dropout(gelu(linear1(x))))))
// Sequences are [B*T, D] with row b*T + t. Parameter names equal torch's state_dict keys
// (linear1, linear2, norm1, norm2, self_attn.out_proj) except self_attn's in_proj, which is
// split into wq/wk/wv/bq/bk/bv (see nn/attention.h). The attention weights get the same dropout
// probability, as in torch.
#pragma once

#include <cstdint>

#include "handretarget/core/random.h"
#include "handretarget/nn/attention.h"
#include "handretarget/nn/dropout.h"
#include "handretarget/nn/layer_norm.h"
#include "handretarget/nn/linear.h"
#include "handretarget/nn/module.h"

namespace handretarget {

struct TransformerEncoderLayerOptions {
  Index d_model = 128;
  Index heads = 4;
  Index ff = 512;
  float dropout = 0.1f;
  std::uint64_t seed = 0;  // seeds the four dropout streams
};

class TransformerEncoderLayer : public Module {
 public:
  // Draws self_attn, then linear1, then linear2 from rng.
  TransformerEncoderLayer(const TransformerEncoderLayerOptions& options, Rng& rng);
  // Its parts' counts: self_attn, linear1, linear2, norm1, norm2.
  static double parameter_count(const TransformerEncoderLayerOptions& options);
  using Module::parameter_count;  // the built module's count, beside the one from options
  // x:[B*T,D] -> [B*T,D]
  Tensor forward(const Tensor& x, Index batch, Index seq);
  // x:[N, seq, D] -> [N, seq, D], eval mode (dropout is the identity).
  OnnxValue lower_onnx(const OnnxValue& x, Index seq) const;
  // x:[m, D], one sample's m frames -> [rows, D]: the layer's output for x's last rows rows
  // (keys and values from all m), eval mode. The residual adds ride in out_proj and linear2.
  PlanValue lower_plan(PlanBuilder& b, const PlanValue& x, Index rows) const;

  const MultiheadAttention& self_attn() const { return self_attn_; }
  const Linear& linear1() const { return linear1_; }
  const Linear& linear2() const { return linear2_; }
  const LayerNorm& norm1() const { return norm1_; }
  const LayerNorm& norm2() const { return norm2_; }
  const TransformerEncoderLayerOptions& options() const { return options_; }

 private:
  TransformerEncoderLayerOptions options_;
  MultiheadAttention self_attn_;
  Linear linear1_;
  Linear linear2_;
  LayerNorm norm1_;
  LayerNorm norm2_;
  Dropout dropout_;
  Dropout dropout1_;
  Dropout dropout2_;
};

}  // namespace handretarget
