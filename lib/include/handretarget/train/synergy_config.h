// The "synergy" section of a training config: which way postural synergies enter training.
//
//   "mode": "none" | "pca-output" | "pca-loss" | "ae-latent"
//     pca-output: the model predicts k PCA components of the standardised encoded targets;
//                 prediction = inverse PCA -> encoded targets -> angles.
//     pca-loss:   the model predicts the encoded targets; the main loss is the MSE of their
//                 projections onto the first k components.
//     ae-latent:  the main loss is the MSE between the frozen encoder's latents of prediction
//                 and target (an autoencoder in -> 512 -> 256 -> L -> 256 -> 512 -> in,
//                 trained on the training targets first).
//   "components": k, "components_of": D   k components; with components_of, k is scaled to this
//                 data as round(k * n_targets / D) (the paper's counts are "of 62" targets)
//   "variance": f                          or the smallest k explaining more than f (sklearn)
//   "latent": L, "latent_of": D            the autoencoder's latent size, scaled the same way
//   "constraint": bool                     add beta * range constraint on the model outputs
//   "alpha", "beta"                        total = alpha * main + beta * constraint (1, 1)
//   "gamma"                                pca-loss / ae-latent only: + gamma * the base loss
//                 (the training loss, e.g. weighted MSE, on the encoded targets); default 0,
//                 the published objective. The projection and latent losses are blind to the
//                 directions they drop; this term holds those directions to the target.
//   "autoencoder": {"hidden": [512, 256], "epochs": 60, "batch_size": 64, "lr": 1e-3,
//                   "weight_decay": 0, "seed": 0}
// Unknown keys and bad values are ConfigErrors naming "synergy.<key>".
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "handretarget/core/json_reader.h"
#include "handretarget/core/shape.h"
#include "handretarget/synergy/synergy_mode.h"

namespace handretarget {


struct SynergyConfig {
  SynergyMode mode = SynergyMode::kNone;
  int components = 0;
  int components_of = 0;
  double variance = 0.0;
  int latent = 0;
  int latent_of = 0;
  bool constraint = false;
  double alpha = 1.0;
  double beta = 1.0;
  double gamma = 0.0;
  std::vector<Index> ae_hidden = {512, 256};
  int ae_epochs = 60;
  int ae_batch_size = 64;
  float ae_lr = 1e-3f;
  float ae_weight_decay = 0.0f;
  std::uint64_t ae_seed = 0;

  // r reads the "synergy" object (a JsonReader child); calls r.finish().
  static SynergyConfig from_reader(JsonReader& r);
  nlohmann::json to_json() const;

  bool uses_pca() const { return mode == SynergyMode::kPcaOutput || mode == SynergyMode::kPcaLoss; }
  const char* mode_name() const { return enum_name(mode, kSynergyModeNames); }
  // k for data with n_targets encoded targets; ConfigError naming the key if out of range.
  int resolve_components(int n_targets) const;
  int resolve_latent(int n_targets) const;
};

}  // namespace handretarget
