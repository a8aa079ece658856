// A trained model as the model file holds it: hand layout, preprocessing (encoding, scaler),
// architecture and weights, and training metadata. Prediction reproduces the preprocessing
// recorded here exactly.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "handretarget/data/encoding.h"
#include "handretarget/data/hand_layout.h"
#include "handretarget/data/scaler.h"
#include "handretarget/core/inference_plan.h"
#include "handretarget/io/model_file.h"
#include "handretarget/models/model.h"
#include "handretarget/synergy/autoencoder.h"
#include "handretarget/synergy/pca.h"
#include "handretarget/synergy/synergy_mode.h"

namespace handretarget {

struct TrainedModel {
  HandLayout layout;
  std::unique_ptr<TargetEncoding> encoding;
  StandardScaler scaler;  // on the encoded targets
  std::unique_ptr<Model> model;
  // Synergies (train/synergy_config.h): none, pca-output (the model predicts the first k PCA
  // components of the scaled targets; outputs_to_scaled applies the inverse PCA), pca-loss or
  // ae-latent (training-only: the model predicts scaled targets). The PCA is kept for
  // pca-output and pca-loss, the frozen autoencoder for ae-latent; both are saved in the file,
  // the mode by its name.
  SynergyMode synergy_mode = SynergyMode::kNone;
  std::optional<Pca> pca;
  std::unique_ptr<Autoencoder> autoencoder;
  // {"zscore_threshold": t, "filter": bool, "context": T} as used in training.
  nlohmann::json preprocessing = nlohmann::json::object();
  // Config, data files and hashes, figures, seed, build: for people, not for prediction.
  nlohmann::json training = nlohmann::json::object();
  // The model file this was read from (docs/model-format.md): its format version, and whether
  // a checksum covers its header (version 2 on). A model built in memory has what a save
  // writes: the current version, protected.
  std::uint32_t format_version = kModelFormatVersion;
  bool header_protected = true;
  // The file's plan section as read (format version 3 on; io/model_plan.h): the whole
  // prediction, window -> n_angles degrees. Null for older files and models built in memory;
  // a save writes the plan lowered from model, whatever this holds.
  std::shared_ptr<const InferencePlan> stored_plan;

  int context() const { return model->io().context; }
  bool outputs_are_components() const { return synergy_mode == SynergyMode::kPcaOutput; }
  // inputs:[N, 4*context] -> raw model outputs [N, outputs], eval mode, no graph, batched.
  Matrix predict_outputs(const Eigen::MatrixXd& inputs) const;
  // Model outputs -> encoded targets in the scaler's (standardised) space: the identity, or the
  // inverse PCA in mode pca-output.
  Eigen::MatrixXd outputs_to_scaled(const Matrix& outputs) const;
  // Scaled encoded targets -> angles [N, n_angles], degrees in (-180, 180].
  Eigen::MatrixXd scaled_to_angles(const Eigen::MatrixXd& scaled) const;
  // Angles -> scaled encoded targets (the regression targets).
  Eigen::MatrixXd angles_to_scaled(const Eigen::MatrixXd& angles) const;
  Eigen::MatrixXd predict_angles(const Eigen::MatrixXd& inputs) const;
  // One line for logs: "fcnn, 27 angles (TIM), euler-sincos 42 targets, context 1, 185k params",
  // ending in "; model file format version 1, unprotected header" for a version-1 file.
  std::string summary() const;
  // "" or one line telling a user the file's header is unprotected (format version 1).
  std::string file_warning() const;
};

// Atomic (see atomic_file.h).
void save_trained_model(const std::string& path, const TrainedModel& m);
std::string serialize_trained_model(const TrainedModel& m);
// ParseError naming the file and field for a truncated, corrupt, wrong-version or inconsistent file.
TrainedModel load_trained_model(const std::string& path);
TrainedModel parse_trained_model(std::string_view bytes, const std::string& name);

}  // namespace handretarget
