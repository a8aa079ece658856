#include "handretarget/models/fcnn.h"

#include <algorithm>
#include <iterator>

#include "handretarget/core/errors.h"
#include "handretarget/core/json_reader.h"
#include "handretarget/core/ops/matmul.h"
#include "handretarget/core/quote.h"
#include "handretarget/models/io_json.h"

namespace handretarget {

namespace {

std::string between_names() {
  std::string known;
  for (const auto& n : kFcnnBetweenNames) known += std::string(known.empty() ? "" : ", ") + n.name;
  return known;
}

// The name a file and a config give the value; a value without one (a cast integer, or an
// enumerator added without its name) is refused rather than written as "?".
const char* between_name(FcnnBetween b) {
  for (const auto& n : kFcnnBetweenNames) {
    if (n.value == b) return n.name;
  }
  throw ConfigError("model.between: value " + std::to_string(static_cast<int>(b)) + " has no name (one of " +
                    between_names() + ")");
}

}  // namespace

FcnnOptions FcnnOptions::from_json(const nlohmann::json& j, const std::string& path) {
  JsonReader r(j, path);
  FcnnOptions o;
  r.get<std::string>("type", "fcnn");
  o.hidden = r.get_int_list<Index>("hidden", o.hidden, 1, kMaxLayerWidth, 1, kMaxHiddenLayers);
  std::vector<std::string> names_read;
  for (FcnnBetween b : o.between) names_read.emplace_back(enum_name(b, kFcnnBetweenNames));
  names_read = r.get<std::vector<std::string>>("between", names_read);
  o.dropout = static_cast<float>(r.get_number("dropout", o.dropout, Range::closed_open(0, 1)));
  o.leaky_slope = static_cast<float>(r.get_number("leaky_slope", o.leaky_slope, Range::closed(0, 1)));
  r.finish();
  if (names_read.size() != o.hidden.size()) {
    r.fail("between", "needs one entry per hidden layer (" + std::to_string(o.hidden.size()) +
                          "), got " + std::to_string(names_read.size()));
  }
  o.between.clear();
  for (const auto& name : names_read) {
    const auto* it = std::find_if(std::begin(kFcnnBetweenNames), std::end(kFcnnBetweenNames),
                                  [&](const auto& n) { return name == n.name; });
    if (it == std::end(kFcnnBetweenNames)) r.fail("between", quote_excerpt(name) + " is not one of " + between_names());
    o.between.push_back(it->value);
  }
  return o;
}

nlohmann::json FcnnOptions::to_json() const {
  std::vector<std::string> names;
  for (FcnnBetween b : between) names.emplace_back(between_name(b));
  return {{"type", "fcnn"},
          {"hidden", hidden},
          {"between", names},
          {"dropout", dropout},
          {"leaky_slope", leaky_slope}};
}

std::vector<LayerSpec> fcnn_layers(const FcnnOptions& options, const ModelIo& io, std::uint64_t seed, Rng& rng) {
  if (io.outputs <= 0) throw ConfigError("fcnn: the model needs at least one output");
  if (options.between.size() != options.hidden.size()) {
    throw ConfigError("fcnn: between needs one entry per hidden layer (" + std::to_string(options.hidden.size()) +
                      "), got " + std::to_string(options.between.size()));
  }
  for (FcnnBetween b : options.between) between_name(b);
  std::vector<LayerSpec> layers;
  Index in = io.frame_inputs * io.context;
  for (std::size_t i = 0; i < options.hidden.size(); ++i) {
    const std::string n = std::to_string(i);
    layers.push_back(Linear::spec(
        "fc" + n, {in, options.hidden[i], true, LinearActivation::kLeakyRelu, options.leaky_slope}, rng));
    if (options.between[i] == FcnnBetween::kBatchNorm) {
      layers.push_back(BatchNorm1d::spec("bn" + n, {options.hidden[i]}));
    } else if (options.between[i] == FcnnBetween::kDropout) {
      // Each dropout layer draws its masks from its own stream derived from the model seed.
      layers.push_back(Dropout::spec("drop" + n, {options.dropout, seed * 1000003ULL + i + 1}));
    }
    in = options.hidden[i];
  }
  layers.push_back(Linear::spec("out", {in, io.outputs, true}, rng, ModuleRole::kHead));
  return layers;
}

double parameter_count(const FcnnOptions& options, const ModelIo& io) {
  Rng unused(0);  // the specs are counted, never built
  return parameter_count(fcnn_layers(options, io, 0, unused));
}

Fcnn::Fcnn(const FcnnOptions& options, const ModelIo& io, std::uint64_t seed)
    : options_(options), io_(io) {
  Rng rng(seed);
  net_ = std::make_unique<Sequential>(fcnn_layers(options, io, seed, rng));
  register_module("", *net_);
  for (std::size_t i = 0; i < net_->size(); ++i) {
    const Layer& l = net_->at(i);
    if (const auto* bn = dynamic_cast<const BatchNorm1d*>(&l)) {
      blocks_.back().norm = bn;
    } else if (const auto* drop = dynamic_cast<const Dropout*>(&l)) {
      blocks_.back().drop = drop;
    } else if (i + 1 < net_->size()) {
      blocks_.push_back({&net_->get<Linear>(i)});
    }
  }
  out_ = &net_->get<Linear>(net_->size() - 1);
}

nlohmann::json Fcnn::architecture() const {
  nlohmann::json j = options_.to_json();
  j["io"] = model_io_to_json(io_);
  return j;
}

Tensor Fcnn::forward(const Tensor& x) {
  if (x.cols() != input_size()) {
    throw ShapeError("fcnn: input is " + x.shape().str() + "; expected [n," +
                     std::to_string(input_size()) + "] (4 glove inputs x context " +
                     std::to_string(io_.context) + ")");
  }
  return net_->forward(x);
}

OnnxValue Fcnn::lower_onnx(const OnnxValue& windows) const {
  OnnxGraph& g = windows.graph();
  return net_->lower_onnx(g.op("Flatten", {windows}, {OnnxAttribute::of_int("axis", 1)}));
}

PlanValue Fcnn::lower_plan(PlanBuilder& b, const PlanValue& x) const { return net_->lower_plan(b, x); }

}  // namespace handretarget
