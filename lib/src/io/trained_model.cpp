#include "handretarget/io/trained_model.h"

#include <set>
#include <sstream>

#include "handretarget/core/errors.h"
#include "handretarget/core/atomic_file.h"
#include "handretarget/io/model_file.h"

namespace handretarget {

namespace {
constexpr Index kPredictBatch = 1024;
constexpr const char* kAutoencoderPrefix = "autoencoder.";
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
  if (synergy_mode == "pca-output") s << ", synergy pca-output (" << model->output_size() << " components)";
  else if (synergy_mode != "none") s << ", trained with synergy " << synergy_mode;
  return s.str();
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
  if (m.synergy_mode != "none" || m.pca || m.autoencoder) {
    nlohmann::json syn = {{"mode", m.synergy_mode}};
    if (m.pca) syn["pca"] = m.pca->to_json();
    if (m.autoencoder) {
      syn["autoencoder"] = m.autoencoder->options().to_json();
      // Prefixed so the names can never meet the regressor's (whose keys have no such root).
      for (auto& [name, value] : m.autoencoder->named_state()) {
        tensors.push_back({std::string(kAutoencoderPrefix) + name, *value});
      }
    }
    header["synergy"] = syn;
  }
  return serialize_model_file(std::move(header), tensors);
}

void save_trained_model(const std::string& path, const TrainedModel& m) {
  write_file_atomically(path, serialize_trained_model(m));
}

TrainedModel parse_trained_model(std::string_view bytes, const std::string& name) {
  ParsedModelFile file = parse_model_file(bytes, name);
  const nlohmann::json& h = file.header;
  auto field = [&](const char* key) -> const nlohmann::json& {
    if (!h.contains(key)) throw ParseError(name + ": header: missing field '" + key + "'");
    return h.at(key);
  };
  if (field("format") != "handretarget-model") {
    throw ParseError(name + ": header.format is " + field("format").dump() +
                     ", expected \"handretarget-model\"");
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
      m.synergy_mode = syn.at("mode").get<std::string>();
      if (m.synergy_mode != "none" && m.synergy_mode != "pca-output" && m.synergy_mode != "pca-loss" &&
          m.synergy_mode != "ae-latent") {
        throw ParseError(name + ": header.synergy.mode \"" + m.synergy_mode +
                         "\" is not one of none, pca-output, pca-loss, ae-latent");
      }
      if (syn.contains("pca")) m.pca = Pca::from_json(syn.at("pca"), "pca");
      if (syn.contains("autoencoder")) {
        m.autoencoder = std::make_unique<Autoencoder>(
            AutoencoderOptions::from_json(syn.at("autoencoder"), "autoencoder"), 0);
      }
      if (m.synergy_mode == "pca-output" && !m.pca) {
        throw ParseError(name + ": header.synergy: mode pca-output needs a 'pca' record");
      }
    }
  } catch (const ParseError&) {
    throw;
  } catch (const std::exception& e) {
    throw ParseError(name + ": header." + part + ": " + e.what());
  }
  if (h.contains("preprocessing")) m.preprocessing = h.at("preprocessing");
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
  // Every state entry must be present exactly once with its shape; nothing extra.
  auto state = m.model->named_state();
  if (m.autoencoder) {
    for (auto& [key, ptr] : m.autoencoder->named_state()) state.emplace_back(kAutoencoderPrefix + key, ptr);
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
  m.model->eval();
  if (m.autoencoder) {
    m.autoencoder->eval();
    m.autoencoder->set_frozen(true);
  }
  return m;
}

TrainedModel load_trained_model(const std::string& path) {
  return parse_trained_model(read_file(path), path);
}

}  // namespace handretarget
