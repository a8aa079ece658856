#include "handretarget/nn/transformer_layer.h"

#include "handretarget/core/ops/activation.h"
#include "handretarget/core/ops/elementwise.h"

namespace handretarget {

namespace {
// Distinct, reproducible stream for each dropout site of a layer.
std::uint64_t stream(std::uint64_t seed, std::uint64_t site) { return seed * 1000003ULL + site; }
}  // namespace

TransformerEncoderLayer::TransformerEncoderLayer(const TransformerEncoderLayerOptions& options,
                                                 Rng& rng)
    : options_(options),
      self_attn_({options.d_model, options.heads, options.dropout, stream(options.seed, 1)}, rng),
      linear1_(LinearOptions{options.d_model, options.ff, true}, rng),
      linear2_(LinearOptions{options.ff, options.d_model, true}, rng),
      norm1_(LayerNormOptions{options.d_model}),
      norm2_(LayerNormOptions{options.d_model}),
      dropout_(DropoutOptions{options.dropout, stream(options.seed, 2)}),
      dropout1_(DropoutOptions{options.dropout, stream(options.seed, 3)}),
      dropout2_(DropoutOptions{options.dropout, stream(options.seed, 4)}) {
  register_module("self_attn", self_attn_);
  register_module("linear1", linear1_);
  register_module("linear2", linear2_);
  register_module("norm1", norm1_);
  register_module("norm2", norm2_);
  // No parameters; registered so that train()/eval() reach them.
  register_module("dropout", dropout_);
  register_module("dropout1", dropout1_);
  register_module("dropout2", dropout2_);
}

double TransformerEncoderLayer::parameter_count(const TransformerEncoderLayerOptions& o) {
  return MultiheadAttention::parameter_count({o.d_model, o.heads, o.dropout, 0}) +
         Linear::parameter_count({o.d_model, o.ff, true}) + Linear::parameter_count({o.ff, o.d_model, true}) +
         2 * LayerNorm::parameter_count({o.d_model});
}

Tensor TransformerEncoderLayer::forward(const Tensor& x, Index batch, Index seq) {
  const Tensor a = dropout1_.forward(self_attn_.forward(x, batch, seq));
  const Tensor h = norm1_.forward(add(x, a));
  const Tensor f = linear2_.forward(dropout_.forward(gelu(linear1_.forward(h))));
  return norm2_.forward(add(h, dropout2_.forward(f)));
}

OnnxValue TransformerEncoderLayer::lower_onnx(const OnnxValue& x, Index seq) const {
  OnnxGraph& g = x.graph();
  auto in = [&g](const char* name, auto&& f) {
    OnnxGraph::Scope s(g, name);
    return f();
  };
  const OnnxValue a = in("self_attn", [&] { return self_attn_.lower_onnx(x, seq); });
  const OnnxValue h = in("norm1", [&] { return norm1_.lower_onnx(x + a); });
  const OnnxValue f1 = in("linear1", [&] { return lower_gelu_onnx(linear1_.lower_onnx(h)); });
  const OnnxValue f = in("linear2", [&] { return linear2_.lower_onnx(f1); });
  return in("norm2", [&] { return norm2_.lower_onnx(h + f); });
}

PlanValue TransformerEncoderLayer::lower_plan(PlanBuilder& b, const PlanValue& x, Index rows) const {
  // The dropouts are the identity in eval mode.
  const PlanValue h = norm1_.lower_plan(b, self_attn_.lower_plan(b, x, rows, {.residual = x.last_rows(rows)}));
  const PlanValue f = linear1_.lower_plan(b, h, {.act = PlanAct::gelu});
  return norm2_.lower_plan(b, linear2_.lower_plan(b, f, {.residual = h}));
}

}  // namespace handretarget
