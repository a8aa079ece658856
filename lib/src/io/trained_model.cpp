#include "handretarget/io/trained_model.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <set>
#include <sstream>

#include "handretarget/core/errors.h"
#include "handretarget/core/json_reader.h"
#include "handretarget/core/quote.h"
#include "handretarget/io/atomic_file.h"
#include "handretarget/io/model_plan.h"
#include "handretarget/io/model_file.h"

namespace handretarget {

namespace {
constexpr Index kPredictBatch = 1024;
// The autoencoder's tensors are "autoencoder.<name>".
constexpr const char* kAutoencoderRoot = "autoencoder";

std::string number_text(double v) {
  std::ostringstream s;
  s.precision(9);
  s << v;
  return s.str();
}

// Prediction runs in float32: a header number finite in double but beyond float's range
// (a scaler mean of 1e308, a leaky slope of 1e308) turns into Inf there and every reply with
// it. Checked in double, before anything converts it (an out-of-range double -> float
// conversion is undefined behaviour).
void check_float_range(const nlohmann::json& j, const std::string& path, const std::string& name) {
  if (j.is_number_float()) {
    const double v = j.get<double>();
    if (!(std::abs(v) <= static_cast<double>(std::numeric_limits<float>::max()))) {
      throw ParseError(name + ": " + path + " is " + json_excerpt(j) +
                       ", outside the float32 range prediction computes in (magnitude at most " +
                       number_text(std::numeric_limits<float>::max()) + ")");
    }
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) check_float_range(j[i], path + "[" + std::to_string(i) + "]", name);
  } else if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) check_float_range(*it, path + "." + it.key(), name);
  }
}

// What the float range of single tensors and header numbers cannot catch: values that are
// finite but make the eval-mode forward non-finite for every input.
void check_model_values(const TrainedModel& m, const std::string& name) {
  for (Index i = 0; i < m.scaler.n_features(); ++i) {
    // Finite and positive in double (StandardScaler checks that); 1e-50 is 0 in float, and
    // transform_row's division by it overflows.
    if (!(static_cast<float>(m.scaler.scale()(i)) > 0.0f)) {
      throw ParseError(name + ": header.scaler.scale[" + std::to_string(i) + "] is " +
                       number_text(m.scaler.scale()(i)) + ", which is 0 in float32; a scale must be at least " +
                       number_text(std::numeric_limits<float>::denorm_min()));
    }
  }
  // The networks' own values (normalisation eps, BatchNorm running variances): each module
  // checks its own (Module::check_values), under the names its tensors have in the file.
  try {
    m.model->check_values("");
    if (m.autoencoder) m.autoencoder->check_values(kAutoencoderRoot);
  } catch (const ParseError& e) {
    throw ParseError(name + ": " + e.what());
  }
}

}  // namespace

Matrix TrainedModel::predict_outputs(const Eigen::MatrixXd& inputs) const {
  if (inputs.cols() != model->input_size()) {
    throw ShapeError("predict: inputs are [" + std::to_string(inputs.rows()) + "," +
                     std::to_string(inputs.cols()) + "]; the model takes " +
                     std::to_string(model->input_size()) + " columns (4 glove inputs x context " +
                     std::to_string(context()) + ")");
  }
  NoGradGuard no_grad;
  const bool was_training = model->is_training();
  model->eval();
  Matrix out(inputs.rows(), model->output_size());
  for (Index s = 0; s < inputs.rows(); s += kPredictBatch) {
    const Index n = std::min(kPredictBatch, inputs.rows() - s);
    Tensor x(inputs.middleRows(s, n).cast<float>());
    out.middleRows(s, n) = model->forward(x).value();
  }
  model->train(was_training);
  return out;
}

Eigen::MatrixXd TrainedModel::outputs_to_scaled(const Matrix& outputs) const {
  if (outputs_are_components()) return pca->inverse_transform(outputs.cast<double>());
  return outputs.cast<double>();
}

Eigen::MatrixXd TrainedModel::scaled_to_angles(const Eigen::MatrixXd& scaled) const {
  return encoding->decode(scaler.inverse_transform(scaled));
}

Eigen::MatrixXd TrainedModel::angles_to_scaled(const Eigen::MatrixXd& angles) const {
  return scaler.transform(encoding->encode(angles));
}

Eigen::MatrixXd TrainedModel::predict_angles(const Eigen::MatrixXd& inputs) const {
  return scaled_to_angles(outputs_to_scaled(predict_outputs(inputs)));
}

std::string TrainedModel::summary() const {
  std::ostringstream s;
  s << model->kind() << ", " << layout.n_angles() << " angles (" << layout.letters() << "), "
    << encoding->name() << " " << encoding->n_encoded() << " targets, context " << context()
    << ", " << model->parameter_count() << " parameters";
  if (synergy_mode == SynergyMode::kPcaOutput) {
    s << ", synergy pca-output (" << model->output_size() << " components)";
  } else if (synergy_mode != SynergyMode::kNone) {
    s << ", trained with synergy " << enum_name(synergy_mode, kSynergyModeNames);
  }
  if (!header_protected) s << "; model file format version " << format_version << ", unprotected header";
  return s.str();
}

std::string TrainedModel::file_warning() const {
  if (header_protected) return "";
  return "model file format version " + std::to_string(format_version) +
         ": unprotected header (its checksum covers the tensor data only, so a corrupted header value "
         "loads unnoticed; files written since format version 2 are checked whole)";
}

std::string serialize_trained_model(const TrainedModel& m) {
  nlohmann::json header;
  header["format"] = "handretarget-model";
  header["layout"] = m.layout.to_json();
  header["encoding"] = m.encoding->to_json();
  header["scaler"] = m.scaler.to_json();
  header["preprocessing"] = m.preprocessing;
  header["architecture"] = m.model->architecture();
  header["training"] = m.training;
  std::vector<NamedMatrix> tensors;
  for (auto& [name, value] : m.model->named_state()) tensors.push_back({name, *value});
  if (m.synergy_mode != SynergyMode::kNone || m.pca || m.autoencoder) {
    nlohmann::json syn = {{"mode", enum_name(m.synergy_mode, kSynergyModeNames)}};
    if (m.pca) syn["pca"] = m.pca->to_json();
    if (m.autoencoder) {
      syn["autoencoder"] = m.autoencoder->options().to_json();
      // Prefixed so the names can never meet the regressor's (whose keys have no such root).
      for (auto& [name, value] : m.autoencoder->named_state()) {
        tensors.push_back({std::string(kAutoencoderRoot) + "." + name, *value});
      }
    }
    header["synergy"] = syn;
  }
  add_plan_section(m, header, tensors);
  return serialize_model_file(std::move(header), tensors);
}

void save_trained_model(const std::string& path, const TrainedModel& m) {
  write_file_atomically(path, serialize_trained_model(m));
}

TrainedModel parse_trained_model(std::string_view bytes, const std::string& name) {
  ParsedModelFile file = parse_model_file(bytes, name);
  const nlohmann::json& h = file.header;
  auto field = [&](const char* key) -> const nlohmann::json& {
    if (!h.contains(key)) throw ParseError(name + ": header: missing field " + quote_excerpt(key));
    return h.at(key);
  };
  if (field("format") != "handretarget-model") {
    throw ParseError(name + ": header.format is " + json_excerpt(field("format")) +
                     ", expected \"handretarget-model\"");
  }
  // The parts prediction reads; "training" is for people and is not used.
  for (const char* key : {"layout", "encoding", "scaler", "synergy", "preprocessing", "architecture"}) {
    if (h.contains(key)) check_float_range(h.at(key), std::string("header.") + key, name);
  }
  TrainedModel m;
  // Config-level errors inside the header are reported as parse errors of this file.
  std::string part;
  try {
    part = "layout";
    m.layout = HandLayout::from_json(field("layout"));
    part = "encoding";
    m.encoding = make_encoding(m.layout, field("encoding"));
    part = "scaler";
    m.scaler = StandardScaler::from_json(field("scaler"));
    part = "architecture";
    m.model = model_from_architecture(field("architecture"));
    if (h.contains("synergy")) {
      part = "synergy";
      const nlohmann::json& syn = h.at("synergy");
      const std::string mode = syn.at("mode").get<std::string>();
      const auto* named = std::find_if(std::begin(kSynergyModeNames), std::end(kSynergyModeNames),
                                       [&](const auto& n) { return mode == n.name; });
      if (named == std::end(kSynergyModeNames)) {
        std::string known;
        for (const auto& n : kSynergyModeNames) known += std::string(known.empty() ? "" : ", ") + n.name;
        throw ParseError(name + ": header.synergy.mode " + quote_excerpt(mode, '"') + " is not one of " + known);
      }
      m.synergy_mode = named->value;
      if (syn.contains("pca")) m.pca = Pca::from_json(syn.at("pca"), "pca");
      if (syn.contains("autoencoder")) {
        m.autoencoder = std::make_unique<Autoencoder>(
            AutoencoderOptions::from_json(syn.at("autoencoder"), "autoencoder"), 0);
      }
      if (m.synergy_mode == SynergyMode::kPcaOutput && !m.pca) {
        throw ParseError(name + ": header.synergy: mode pca-output needs a 'pca' record");
      }
    }
  } catch (const ParseError&) {
    throw;
  } catch (const std::exception& e) {
    throw ParseError(name + ": header." + part + ": " + e.what());
  }
  m.format_version = file.format_version;
  m.header_protected = file.header_protected;
  if (h.contains("preprocessing")) m.preprocessing = h.at("preprocessing");
  // Training windows and the network both used T frames; two different values mean one of them
  // was altered, and the stream history would be built for the wrong one.
  if (m.preprocessing.is_object() && m.preprocessing.contains("context")) {
    const nlohmann::json& c = m.preprocessing.at("context");
    if (!c.is_number_integer() || c.get<long long>() != m.context()) {
      throw ParseError(name + ": header.preprocessing.context is " + json_excerpt(c) +
                       " but header.architecture.io.context is " + std::to_string(m.context()) +
                       "; they must be the same number of frames");
    }
  }
  if (h.contains("training")) m.training = h.at("training");
  if (m.scaler.n_features() != m.encoding->n_encoded()) {
    throw ParseError(name + ": scaler has " + std::to_string(m.scaler.n_features()) +
                     " columns, the encoding has " + std::to_string(m.encoding->n_encoded()));
  }
  if (m.pca && m.pca->n_features() != m.encoding->n_encoded()) {
    throw ParseError(name + ": header.synergy.pca has " + std::to_string(m.pca->n_features()) +
                     " features, the encoding has " + std::to_string(m.encoding->n_encoded()));
  }
  if (m.autoencoder && m.autoencoder->options().in != m.encoding->n_encoded()) {
    throw ParseError(name + ": header.synergy.autoencoder takes " + std::to_string(m.autoencoder->options().in) +
                     " inputs, the encoding has " + std::to_string(m.encoding->n_encoded()));
  }
  const Index expected_outputs = m.outputs_are_components() ? m.pca->n_components() : m.encoding->n_encoded();
  if (m.model->output_size() != expected_outputs) {
    throw ParseError(name + ": the model has " + std::to_string(m.model->output_size()) + " outputs, " +
                     (m.outputs_are_components() ? "the PCA (synergy mode pca-output) has "
                                                 : "the encoding expects ") +
                     std::to_string(expected_outputs));
  }
  if (m.format_version >= 3) {
    m.stored_plan = read_plan_section(h, file.tensors, name, m.model->input_size(), m.layout.n_angles());
  } else {
    ignore_plan_section(file.tensors);
  }
  // Every state entry must be present exactly once with its shape; nothing extra.
  auto state = m.model->named_state();
  if (m.autoencoder) {
    for (auto& [key, ptr] : m.autoencoder->named_state()) {
      state.emplace_back(std::string(kAutoencoderRoot) + "." + key, ptr);
    }
  }
  std::set<std::string> expected;
  for (auto& [key, ptr] : state) expected.insert(key);
  std::set<std::string> seen;
  for (NamedMatrix& t : file.tensors) {
    if (!expected.count(t.name)) {
      throw ParseError(name + ": tensor '" + t.name + "' is not part of the " + m.model->kind() +
                       " architecture");
    }
    if (!seen.insert(t.name).second) throw ParseError(name + ": tensor '" + t.name + "' appears twice");
  }
  for (auto& entry : state) {
    // Not a structured binding: clang before 16 cannot capture one in a lambda (P1091).
    const std::string& key = entry.first;
    auto& ptr = entry.second;
    auto it = std::find_if(file.tensors.begin(), file.tensors.end(),
                           [&](const NamedMatrix& t) { return t.name == key; });
    if (it == file.tensors.end()) throw ParseError(name + ": missing tensor '" + key + "'");
    if (it->value.rows() != ptr->rows() || it->value.cols() != ptr->cols()) {
      throw ParseError(name + ": tensor '" + key + "' is [" + std::to_string(it->value.rows()) + "," +
                       std::to_string(it->value.cols()) + "], the architecture expects [" +
                       std::to_string(ptr->rows()) + "," + std::to_string(ptr->cols()) + "]");
    }
    *ptr = std::move(it->value);
  }
  check_model_values(m, name);
  m.model->eval();
  if (m.autoencoder) {
    m.autoencoder->eval();
    m.autoencoder->set_frozen(true);
  }
  return m;
}

TrainedModel load_trained_model(const std::string& path) {
  return parse_trained_model(read_model_file(path), path);
}

}  // namespace handretarget
