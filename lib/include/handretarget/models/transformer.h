// The published Transformer regressor, generalised to a context of T glove frames:
//   per frame: embed = Linear(4,E) GELU Linear(E,D) LayerNorm(D)
//   + sinusoidal positions (sin on even, cos on odd dims, base 10000, oldest frame = 0), dropout
//   layers x post-norm TransformerEncoderLayer(D, heads, ff, dropout, GELU)
//   the newest frame's output -> one head per finger Linear(D,H) GELU Linear(H, finger_sizes[f]),
//   concatenated in finger order -> optional synergy Linear(sum finger_sizes, k)
// Input [B, 4*T]: frame t in columns 4t..4t+3, oldest first; inside, sequences are [B*T, D] with
// row b*T + t. Output [B, io.outputs]. With T = 1 and the defaults this is the published model.
//
// Parameter names (ours -> torch HandTransformer state_dict):
//   embed.{0,2,3}.{weight,bias}                        -> same keys
//   encoder.layers.{i}.self_attn.{wq,wk,wv}            -> ...self_attn.in_proj_weight rows
//                                                         [0,D), [D,2D), [2D,3D)
//   encoder.layers.{i}.self_attn.{bq,bk,bv}            -> ...self_attn.in_proj_bias, same chunks
//   encoder.layers.{i}.{self_attn.out_proj,linear1,linear2,norm1,norm2}.{weight,bias} -> same keys
//   heads.{f}.mlp.{0,2}.{weight,bias}                  -> same keys
//   synergy.{weight,bias}                              -> (no torch counterpart)
// Biases and LayerNorm weights are [1,n] here and [n] in torch.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "handretarget/models/model.h"
#include "handretarget/nn/dropout.h"
#include "handretarget/nn/layer_norm.h"
#include "handretarget/nn/linear.h"
#include "handretarget/nn/sequential.h"
#include "handretarget/nn/transformer_layer.h"

namespace handretarget {

struct TransformerOptions {
  Index d_model = 128;
  Index heads = 4;
  int layers = 3;
  Index ff = 512;
  float dropout = 0.1f;
  Index embed_hidden = 64;
  Index head_hidden = 64;
  Index synergy_outputs = 0;  // 0: no synergy layer

  // Strict: unknown keys and bad values are ConfigErrors naming the key under path.
  static TransformerOptions from_json(const nlohmann::json& j, const std::string& path);
  nlohmann::json to_json() const;  // includes "type": "transformer"
};

// The per-frame embedding "0" Linear(in,E)+GELU, "2" Linear(E,D), "3" LayerNorm(D) (torch's
// nn.Sequential indices), and one finger's head "mlp.0" Linear(D,H)+GELU, "mlp.2" Linear(H,out),
// as layer lists; their Linear weights are drawn from rng when built.
std::vector<LayerSpec> transformer_embed_layers(const TransformerOptions& options, Index in, Rng& rng);
std::vector<LayerSpec> transformer_head_layers(const TransformerOptions& options, Index out, Rng& rng);
// The parameter count of a HandTransformer built from options and io, from the layer lists and
// the encoder layer's count, without building it.
double parameter_count(const TransformerOptions& options, const ModelIo& io);

// [T, D] table: row t, column 2i = sin(t / 10000^(2i/D)), column 2i+1 = cos of the same angle.
Matrix sinusoidal_positions(Index seq, Index d_model);

class HandTransformer : public Model {
 public:
  // ConfigError when io and options disagree (outputs vs finger_sizes / synergy_outputs, heads
  // not dividing d_model, odd d_model, ...).
  HandTransformer(const TransformerOptions& options, const ModelIo& io, std::uint64_t seed);
  std::string kind() const override { return "transformer"; }
  nlohmann::json architecture() const override;
  const ModelIo& io() const override { return io_; }
  // x:[B, frame_inputs*context] -> [B, outputs]
  Tensor forward(const Tensor& x) override;
  // [N, T, 4] -> [N, outputs]: the same steps on [N, T, D] values (MatMul broadcasts over N and
  // T); the newest frame is taken with Gather(axis 1, T-1) before the heads.
  OnnxValue lower_onnx(const OnnxValue& windows) const override;
  // [1, 4T] -> [1, outputs] as plan steps: the frames as [T, 4] rows; the last encoder layer
  // computes only the newest row (nothing else reaches the heads); at T = 1 each attention is
  // one dense layer (nn/attention.h).
  PlanValue lower_plan(PlanBuilder& b, const PlanValue& x) const override;

  // Read access to the layers.
  const Sequential& embed() const { return *embed_; }  // transformer_embed_layers
  const std::vector<std::unique_ptr<TransformerEncoderLayer>>& layers() const { return layers_; }
  const std::vector<std::unique_ptr<Sequential>>& heads() const { return heads_; }  // transformer_head_layers
  const Linear* synergy() const { return synergy_.get(); }  // null without a synergy layer
  const Matrix& positions() const { return positions_; }    // [context, d_model]
  const TransformerOptions& options() const { return options_; }

 private:
  TransformerOptions options_;
  ModelIo io_;
  std::unique_ptr<Sequential> embed_;
  Matrix positions_;
  std::unique_ptr<Dropout> pos_dropout_;
  std::vector<std::unique_ptr<TransformerEncoderLayer>> layers_;
  std::vector<std::unique_ptr<Sequential>> heads_;
  std::unique_ptr<Linear> synergy_;
};

}  // namespace handretarget
