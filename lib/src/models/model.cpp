#include "handretarget/models/model.h"

#include <cstdio>
#include <new>

#include "handretarget/core/errors.h"
#include "handretarget/core/json_reader.h"
#include "handretarget/core/quote.h"
#include "handretarget/models/fcnn.h"
#include "handretarget/models/io_json.h"
#include "handretarget/models/transformer.h"

namespace handretarget {

OnnxValue Model::lower_onnx(const OnnxValue&) const {
  throw ConfigError("model kind '" + kind() + "' has no ONNX lowering; it cannot be exported");
}

PlanValue Model::lower_plan(PlanBuilder&, const PlanValue&) const { return {}; }

namespace {
std::string with_commas(double v) {
  const std::string digits = std::to_string(static_cast<unsigned long long>(v));
  std::string out;
  for (std::size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) out.push_back(',');
    out.push_back(digits[i]);
  }
  return out;
}

std::string float_bytes(double parameters) {
  const double mb = parameters * 4.0 / 1e6;
  char buf[32];
  std::snprintf(buf, sizeof buf, mb >= 1000 ? "%.1f GB" : "%.0f MB", mb >= 1000 ? mb / 1000 : mb);
  return buf;
}
}  // namespace

void build_within_budget(const std::string& what, double parameters, const std::string& options_key,
                         const std::function<void()>& build) {
  const std::string size = what + " of these sizes has " + with_commas(parameters) + " parameters (" +
                           float_bytes(parameters) + " of float32 weights)";
  if (parameters > kMaxParameters) {
    throw ConfigError(options_key + ": a " + size + ", more than the limit of " + with_commas(kMaxParameters) +
                      " (docs/reliability.md); choose smaller sizes");
  }
  try {
    build();
  } catch (const std::bad_alloc&) {
    throw ConfigError(options_key + ": not enough memory to build it: a " + size + "; choose smaller sizes");
  }
}

nlohmann::json model_io_to_json(const ModelIo& io) {
  return {{"frame_inputs", io.frame_inputs},
          {"context", io.context},
          {"outputs", io.outputs},
          {"finger_sizes", io.finger_sizes}};
}

ModelIo model_io_from_json(const nlohmann::json& j, const std::string& path) {
  JsonReader r(j, path);
  ModelIo io;
  io.frame_inputs = r.require_int<Index>("frame_inputs", 1, kMaxLayerWidth);
  io.context = r.require_int("context", 1, kMaxContext);
  io.outputs = r.require_int<Index>("outputs", 1, kMaxLayerWidth);
  io.finger_sizes = r.require_int_list<int>("finger_sizes", 1, static_cast<int>(kMaxLayerWidth), 0, 64);
  r.finish();
  return io;
}

namespace {

double count_fcnn(const nlohmann::json& options, const ModelIo& io) {
  return parameter_count(FcnnOptions::from_json(options, "model"), io);
}

double count_transformer(const nlohmann::json& options, const ModelIo& io) {
  return parameter_count(TransformerOptions::from_json(options, "model"), io);
}

std::unique_ptr<Model> make_fcnn(const nlohmann::json& options, const ModelIo& io, std::uint64_t seed) {
  const FcnnOptions o = FcnnOptions::from_json(options, "model");
  std::unique_ptr<Model> model;
  build_within_budget("fcnn", parameter_count(o, io), "model.hidden",
                      [&] { model = std::make_unique<Fcnn>(o, io, seed); });
  return model;
}

std::unique_ptr<Model> make_transformer(const nlohmann::json& options, const ModelIo& io, std::uint64_t seed) {
  const TransformerOptions o = TransformerOptions::from_json(options, "model");
  std::unique_ptr<Model> model;
  build_within_budget("transformer", parameter_count(o, io), "model (d_model, ff, layers, embed_hidden, head_hidden)",
                      [&] { model = std::make_unique<HandTransformer>(o, io, seed); });
  return model;
}

using ModelFactory = std::unique_ptr<Model> (*)(const nlohmann::json&, const ModelIo&, std::uint64_t);
using ModelCounter = double (*)(const nlohmann::json&, const ModelIo&);

struct ModelEntry {
  const char* type;  // the options' "type", Model::kind()
  ModelFactory make;
  ModelCounter count;  // the parameters make would allocate, from the same layer lists
};

// The model registry, as the encodings' (data/encoding.cpp). To add an architecture, add one
// line here (and its #include above). The factory reads the whole options object strictly
// (unknown keys are ConfigErrors naming them) and builds through build_within_budget; the
// counter gives the count from the architecture's layer lists (nn/sequential.h LayerSpec).
const ModelEntry kModels[] = {
    {"fcnn", &make_fcnn, &count_fcnn},
    {"transformer", &make_transformer, &count_transformer},
};

const ModelEntry& entry_of(const nlohmann::json& options) {
  if (!options.is_object()) throw ConfigError("model: expected a JSON object");
  const std::string type = options.value("type", std::string("fcnn"));
  for (const ModelEntry& e : kModels) {
    if (type == e.type) return e;
  }
  std::string known;
  for (const ModelEntry& e : kModels) known += std::string(known.empty() ? "" : ", ") + e.type;
  throw ConfigError("model.type: " + quote_excerpt(type) + " is not one of " + known);
}

}  // namespace

std::unique_ptr<Model> make_model(const nlohmann::json& options, const ModelIo& io,
                                  std::uint64_t seed) {
  return entry_of(options).make(options, io, seed);
}

double model_parameter_count(const nlohmann::json& options, const ModelIo& io) {
  return entry_of(options).count(options, io);
}

std::unique_ptr<Model> model_from_architecture(const nlohmann::json& architecture) {
  if (!architecture.is_object() || !architecture.contains("io")) {
    throw ConfigError("architecture: expected an object with an 'io' record");
  }
  nlohmann::json options = architecture;
  options.erase("io");
  const ModelIo io = model_io_from_json(architecture.at("io"), "architecture.io");
  // Seed 0: every parameter is overwritten by the loaded weights.
  return make_model(options, io, 0);
}

}  // namespace handretarget
