#include "handretarget/models/transformer.h"

#include <cmath>
#include <numeric>

#include "handretarget/core/errors.h"
#include "handretarget/core/json_reader.h"
#include "handretarget/core/ops/activation.h"
#include "handretarget/core/ops/shape_ops.h"
#include "handretarget/models/io_json.h"

namespace handretarget {

TransformerOptions TransformerOptions::from_json(const nlohmann::json& j, const std::string& path) {
  JsonReader r(j, path);
  TransformerOptions o;
  r.get<std::string>("type", "transformer");
  o.d_model = r.get_int<Index>("d_model", o.d_model, 2, kMaxLayerWidth);
  o.heads = r.get_int<Index>("heads", o.heads, 1, kMaxLayerWidth);
  o.layers = r.get_int("layers", o.layers, 0, static_cast<int>(kMaxHiddenLayers));
  o.ff = r.get_int<Index>("ff", o.ff, 1, kMaxLayerWidth);
  o.dropout = static_cast<float>(r.get_number("dropout", o.dropout, Range::closed_open(0, 1)));
  o.embed_hidden = r.get_int<Index>("embed_hidden", o.embed_hidden, 1, kMaxLayerWidth);
  o.head_hidden = r.get_int<Index>("head_hidden", o.head_hidden, 1, kMaxLayerWidth);
  o.synergy_outputs = r.get_int<Index>("synergy_outputs", o.synergy_outputs, 0, kMaxLayerWidth);
  r.finish();
  if (o.d_model % 2 != 0) r.fail("d_model", "must be even (sin and cos positions), got " + std::to_string(o.d_model));
  if (o.d_model % o.heads != 0) {
    r.fail("heads", std::to_string(o.heads) + " does not divide d_model " + std::to_string(o.d_model));
  }
  return o;
}

namespace {
TransformerEncoderLayerOptions layer_options(const TransformerOptions& o, std::uint64_t seed, int i) {
  return {o.d_model, o.heads, o.ff, o.dropout, seed * 1009ULL + std::uint64_t(i) + 1};
}
LinearOptions synergy_options(const TransformerOptions& o, const ModelIo& io) {
  return {std::accumulate(io.finger_sizes.begin(), io.finger_sizes.end(), Index{0}), o.synergy_outputs, true};
}
}  // namespace

std::vector<LayerSpec> transformer_embed_layers(const TransformerOptions& o, Index in, Rng& rng) {
  return {Linear::spec("0", {in, o.embed_hidden, true, LinearActivation::kGelu}, rng),
          Linear::spec("2", {o.embed_hidden, o.d_model, true}, rng), LayerNorm::spec("3", {o.d_model})};
}

std::vector<LayerSpec> transformer_head_layers(const TransformerOptions& o, Index out, Rng& rng) {
  return {Linear::spec("mlp.0", {o.d_model, o.head_hidden, true, LinearActivation::kGelu}, rng),
          Linear::spec("mlp.2", {o.head_hidden, out, true}, rng)};
}

double parameter_count(const TransformerOptions& o, const ModelIo& io) {
  Rng unused(0);  // the specs are counted, never built
  double n = parameter_count(transformer_embed_layers(o, io.frame_inputs, unused));
  n += double(o.layers) * TransformerEncoderLayer::parameter_count(layer_options(o, 0, 0));
  for (int size : io.finger_sizes) n += parameter_count(transformer_head_layers(o, size, unused));
  if (o.synergy_outputs > 0) n += Linear::parameter_count(synergy_options(o, io));
  return n;
}

nlohmann::json TransformerOptions::to_json() const {
  return {{"type", "transformer"},         {"d_model", d_model},
          {"heads", heads},                {"layers", layers},
          {"ff", ff},                      {"dropout", dropout},
          {"embed_hidden", embed_hidden},  {"head_hidden", head_hidden},
          {"synergy_outputs", synergy_outputs}};
}

Matrix sinusoidal_positions(Index seq, Index d_model) {
  // Float arithmetic in torch's order (div = exp(2i * -ln(10000)/D), angle = t * div), so the
  // table agrees with the reference's to the last bit or two.
  Matrix pe = Matrix::Zero(seq, d_model);
  const float k = -std::log(10000.0f) / static_cast<float>(d_model);
  for (Index i = 0; 2 * i < d_model; ++i) {
    const float div = std::exp(static_cast<float>(2 * i) * k);
    for (Index t = 0; t < seq; ++t) {
      const float a = static_cast<float>(t) * div;
      pe(t, 2 * i) = std::sin(a);
      if (2 * i + 1 < d_model) pe(t, 2 * i + 1) = std::cos(a);
    }
  }
  return pe;
}

namespace {
void check_io(const TransformerOptions& o, const ModelIo& io) {
  if (io.frame_inputs <= 0 || io.context <= 0) {
    throw ConfigError("transformer: io.frame_inputs and io.context must be positive");
  }
  if (io.finger_sizes.empty()) throw ConfigError("transformer: io.finger_sizes is empty (one head per finger)");
  for (int s : io.finger_sizes) {
    if (s <= 0) throw ConfigError("transformer: io.finger_sizes entries must be positive");
  }
  const Index total = std::accumulate(io.finger_sizes.begin(), io.finger_sizes.end(), Index{0});
  if (o.synergy_outputs > 0 && io.outputs != o.synergy_outputs) {
    throw ConfigError("transformer: synergy_outputs is " + std::to_string(o.synergy_outputs) +
                      " but io.outputs is " + std::to_string(io.outputs) + "; they must be equal");
  }
  if (o.synergy_outputs == 0 && io.outputs != total) {
    throw ConfigError("transformer: io.outputs is " + std::to_string(io.outputs) +
                      " but finger_sizes sum to " + std::to_string(total) +
                      "; without a synergy layer they must be equal");
  }
  if (o.d_model <= 0 || o.d_model % 2 != 0 || o.heads <= 0 || o.d_model % o.heads != 0) {
    throw ConfigError("transformer: d_model must be positive and even, and heads must divide it");
  }
}
}  // namespace

HandTransformer::HandTransformer(const TransformerOptions& options, const ModelIo& io,
                                 std::uint64_t seed)
    : options_(options), io_(io) {
  check_io(options, io);
  Rng rng(seed);
  // Dropout streams derive from the model seed, one per site (layer i uses seed*1009 + i + 1).
  embed_ = std::make_unique<Sequential>(transformer_embed_layers(options, io.frame_inputs, rng));
  register_module("embed", *embed_);
  positions_ = sinusoidal_positions(io.context, options.d_model);
  pos_dropout_ = std::make_unique<Dropout>(DropoutOptions{options.dropout, seed * 1000003ULL + 7});
  register_module("pe.drop", *pos_dropout_);
  for (int i = 0; i < options.layers; ++i) {
    layers_.push_back(std::make_unique<TransformerEncoderLayer>(layer_options(options, seed, i), rng));
    register_module("encoder.layers." + std::to_string(i), *layers_.back());
  }
  for (std::size_t f = 0; f < io.finger_sizes.size(); ++f) {
    heads_.push_back(std::make_unique<Sequential>(transformer_head_layers(options, io.finger_sizes[f], rng)));
    register_module("heads." + std::to_string(f), *heads_.back(), ModuleRole::kHead);
  }
  if (options.synergy_outputs > 0) {
    synergy_ = std::make_unique<Linear>(synergy_options(options, io), rng);
    register_module("synergy", *synergy_, ModuleRole::kHead);
  }
}

nlohmann::json HandTransformer::architecture() const {
  nlohmann::json j = options_.to_json();
  j["io"] = model_io_to_json(io_);
  return j;
}

Tensor HandTransformer::forward(const Tensor& x) {
  const Index seq = io_.context;
  const Index d = options_.d_model;
  if (x.cols() != input_size()) {
    throw ShapeError("transformer: input is " + x.shape().str() + "; expected [n," +
                     std::to_string(input_size()) + "] (" + std::to_string(io_.frame_inputs) +
                     " glove inputs x context " + std::to_string(seq) + ")");
  }
  const Index batch = x.rows();
  // [B, 4T] and [B*T, 4] are the same row-major buffer: row b*T + t is frame t of sample b.
  Tensor h = seq == 1 ? x : reshape(x, batch * seq, io_.frame_inputs);
  h = embed_->forward(h);
  h = pos_dropout_->forward(add_row_table(h, positions_));
  for (auto& layer : layers_) h = layer->forward(h, batch, seq);
  // The newest frame is the last row of each sample: columns (T-1)*D.. of the [B, T*D] view.
  if (seq > 1) h = slice_cols(reshape(h, batch, seq * d), (seq - 1) * d, d);
  std::vector<Tensor> outs;
  outs.reserve(heads_.size());
  for (auto& head : heads_) outs.push_back(head->forward(h));
  Tensor y = outs.size() == 1 ? outs[0] : concat_cols(outs);
  return synergy_ ? synergy_->forward(y) : y;
}

OnnxValue HandTransformer::lower_onnx(const OnnxValue& windows) const {
  OnnxGraph& g = windows.graph();
  const Index seq = io_.context;
  OnnxValue h;
  {
    OnnxGraph::Scope s(g, "embed");
    h = embed_->lower_onnx(windows);
  }
  h = h + g.add_matrix("pe", positions_);  // [T, D] broadcasts over N
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    OnnxGraph::Scope s(g, "encoder.layers." + std::to_string(i));
    h = layers_[i]->lower_onnx(h, seq);
  }
  h = h.take(1, seq - 1);  // [N, D], the newest frame
  std::vector<OnnxValue> outs;
  for (std::size_t f = 0; f < heads_.size(); ++f) {
    OnnxGraph::Scope s(g, "heads." + std::to_string(f));
    outs.push_back(heads_[f]->lower_onnx(h));
  }
  OnnxValue y = onnx_concat(outs, 1);
  if (synergy_) {
    OnnxGraph::Scope s(g, "synergy");
    y = synergy_->lower_onnx(y);
  }
  return y;
}

PlanValue HandTransformer::lower_plan(PlanBuilder& b, const PlanValue& x) const {
  PlanValue h = b.add_rows(embed_->lower_plan(b, x.reshape(io_.context, io_.frame_inputs)), positions_);
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    h = layers_[i]->lower_plan(b, h, i + 1 == layers_.size() ? 1 : h.rows());
  }
  h = h.last_rows(1);
  std::vector<PlanValue> outs;
  for (const auto& head : heads_) outs.push_back(head->lower_plan(b, h));
  const PlanValue y = b.concat_cols(outs);
  return synergy_ ? synergy_->lower_plan(b, y) : y;
}

}  // namespace handretarget
