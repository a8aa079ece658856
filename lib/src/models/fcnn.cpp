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

double parameter_count(const FcnnOptions& options, const ModelIo& io) {
  double parameters = 0;
  double in = double(io.frame_inputs) * double(io.context);
  for (std::size_t i = 0; i < options.hidden.size(); ++i) {
    const double h = double(options.hidden[i]);
    parameters += in * h + h + (i < options.between.size() && options.between[i] == FcnnBetween::kBatchNorm ? 2 * h : 0);
    in = h;
  }
  return parameters + in * double(io.outputs) + double(io.outputs);
}

Fcnn::Fcnn(const FcnnOptions& options, const ModelIo& io, std::uint64_t seed)
    : options_(options), io_(io) {
  if (io.outputs <= 0) throw ConfigError("fcnn: the model needs at least one output");
  if (options.between.size() != options.hidden.size()) {
    throw ConfigError("fcnn: between needs one entry per hidden layer (" + std::to_string(options.hidden.size()) +
                      "), got " + std::to_string(options.between.size()));
  }
  for (FcnnBetween b : options.between) between_name(b);
  Rng rng(seed);
  Index in = input_size();
  for (std::size_t i = 0; i < options.hidden.size(); ++i) {
    Block b;
    b.linear = std::make_unique<Linear>(LinearOptions{in, options.hidden[i], true}, rng);
    register_module("fc" + std::to_string(i), *b.linear);
    if (options.between[i] == FcnnBetween::kBatchNorm) {
      b.norm = std::make_unique<BatchNorm1d>(BatchNormOptions{options.hidden[i]});
      register_module("bn" + std::to_string(i), *b.norm);
    } else if (options.between[i] == FcnnBetween::kDropout) {
      // Each dropout layer draws its masks from its own stream derived from the model seed.
      b.drop = std::make_unique<Dropout>(DropoutOptions{options.dropout, seed * 1000003ULL + i + 1});
      register_module("drop" + std::to_string(i), *b.drop);
    }
    in = options.hidden[i];
    blocks_.push_back(std::move(b));
  }
  out_ = std::make_unique<Linear>(LinearOptions{in, io.outputs, true}, rng);
  register_module("out", *out_);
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
  Tensor h = x;
  for (Block& b : blocks_) {
    // One fused op (product, bias, activation): a graph node and a pass fewer per layer.
    h = linear_leaky_relu(h, b.linear->weight(), b.linear->bias(), options_.leaky_slope);
    if (b.norm) h = b.norm->forward(h);
    if (b.drop) h = b.drop->forward(h);
  }
  return out_->forward(h);
}

OnnxValue Fcnn::lower_onnx(const OnnxValue& windows) const {
  OnnxGraph& g = windows.graph();
  OnnxValue h = g.op("Flatten", {windows}, {OnnxAttribute::of_int("axis", 1)});
  for (std::size_t i = 0; i < blocks_.size(); ++i) {
    const Block& b = blocks_[i];
    {
      OnnxGraph::Scope s(g, "fc" + std::to_string(i));
      h = g.op("LeakyRelu", {b.linear->lower_onnx(h)}, {OnnxAttribute::of_float("alpha", options_.leaky_slope)});
    }
    if (b.norm) {
      OnnxGraph::Scope s(g, "bn" + std::to_string(i));
      h = b.norm->lower_onnx(h);
    }
    if (b.drop) h = b.drop->lower_onnx(h);
  }
  OnnxGraph::Scope s(g, "out");
  return out_->lower_onnx(h);
}

PlanValue Fcnn::lower_plan(PlanBuilder& b, const PlanValue& x) const {
  PlanValue h = x;
  for (const Block& blk : blocks_) {
    h = blk.linear->lower_plan(b, h, {.act = PlanAct::leaky_relu, .slope = options_.leaky_slope});
    if (blk.norm) h = blk.norm->lower_plan(b, h);
    if (blk.drop) h = blk.drop->lower_plan(b, h);
  }
  return out_->lower_plan(b, h);
}

}  // namespace handretarget
