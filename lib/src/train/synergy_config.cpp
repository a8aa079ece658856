#include "handretarget/train/synergy_config.h"

#include <cmath>

#include "handretarget/core/errors.h"

namespace handretarget {

SynergyConfig SynergyConfig::from_reader(JsonReader& r) {
  SynergyConfig s;
  s.mode = r.get_choice("mode", s.mode, {"none", "pca-output", "pca-loss", "ae-latent"});
  s.components = r.get<int>("components", s.components);
  s.components_of = r.get<int>("components_of", s.components_of);
  s.variance = r.get<double>("variance", s.variance);
  s.latent = r.get<int>("latent", s.latent);
  s.latent_of = r.get<int>("latent_of", s.latent_of);
  s.constraint = r.get<bool>("constraint", s.constraint);
  s.alpha = r.get<double>("alpha", s.alpha);
  s.beta = r.get<double>("beta", s.beta);
  s.gamma = r.get<double>("gamma", s.gamma);
  {
    JsonReader a = r.child("autoencoder");
    s.ae_hidden = a.get<std::vector<Index>>("hidden", s.ae_hidden);
    s.ae_epochs = a.get<int>("epochs", s.ae_epochs);
    s.ae_batch_size = a.get<int>("batch_size", s.ae_batch_size);
    s.ae_lr = a.get<float>("lr", s.ae_lr);
    s.ae_weight_decay = a.get<float>("weight_decay", s.ae_weight_decay);
    s.ae_seed = a.get<std::uint64_t>("seed", s.ae_seed);
    a.finish();
    for (Index h : s.ae_hidden) {
      if (h < 1) a.fail("hidden", "layer sizes must be positive");
    }
    if (s.ae_epochs < 1) a.fail("epochs", "must be >= 1");
    if (s.ae_batch_size < 2) a.fail("batch_size", "must be >= 2");
    if (!(s.ae_lr > 0)) a.fail("lr", "must be positive");
    if (s.ae_weight_decay < 0) a.fail("weight_decay", "must be >= 0");
  }
  r.finish();
  if (s.components < 0) r.fail("components", "must be positive (or absent)");
  if (s.components_of < 0) r.fail("components_of", "must be positive (or absent)");
  if (s.latent < 0) r.fail("latent", "must be positive (or absent)");
  if (s.latent_of < 0) r.fail("latent_of", "must be positive (or absent)");
  if (!(s.variance >= 0 && s.variance <= 1)) r.fail("variance", "must be in (0, 1]");
  if (!(s.alpha >= 0) || !std::isfinite(s.alpha)) r.fail("alpha", "must be a finite number >= 0");
  if (!(s.beta >= 0) || !std::isfinite(s.beta)) r.fail("beta", "must be a finite number >= 0");
  if (!(s.gamma >= 0) || !std::isfinite(s.gamma)) r.fail("gamma", "must be a finite number >= 0");
  if (s.gamma > 0 && s.mode != "pca-loss" && s.mode != "ae-latent") {
    r.fail("gamma", "adds the base loss to a pca-loss or ae-latent objective; mode \"" + s.mode +
                        "\" already trains on it");
  }
  if (s.uses_pca()) {
    if (s.components > 0 && s.variance > 0) {
      r.fail("variance", "give either \"components\" or \"variance\" for mode \"" + s.mode + "\", not both");
    }
    if (s.components == 0 && s.variance == 0) {
      r.fail("components", "mode \"" + s.mode + "\" needs \"components\" (a count) or \"variance\" (a fraction)");
    }
  } else if (s.components > 0 || s.variance > 0 || s.components_of > 0) {
    r.fail(s.components > 0 ? "components" : s.variance > 0 ? "variance" : "components_of",
           "only applies to modes pca-output and pca-loss, not \"" + s.mode + "\"");
  }
  if (s.mode == "ae-latent") {
    if (s.latent == 0) r.fail("latent", "mode \"ae-latent\" needs \"latent\" (the autoencoder's latent size)");
  } else if (s.latent > 0 || s.latent_of > 0) {
    r.fail(s.latent > 0 ? "latent" : "latent_of", "only applies to mode ae-latent, not \"" + s.mode + "\"");
  }
  return s;
}

nlohmann::json SynergyConfig::to_json() const {
  return {{"mode", mode},
          {"components", components},
          {"components_of", components_of},
          {"variance", variance},
          {"latent", latent},
          {"latent_of", latent_of},
          {"constraint", constraint},
          {"alpha", alpha},
          {"beta", beta},
          {"gamma", gamma},
          {"autoencoder",
           {{"hidden", ae_hidden},
            {"epochs", ae_epochs},
            {"batch_size", ae_batch_size},
            {"lr", ae_lr},
            {"weight_decay", ae_weight_decay},
            {"seed", ae_seed}}}};
}

namespace {
int scaled_count(int count, int of, int n_targets, const char* key, const char* of_key) {
  int k = count;
  if (of > 0) k = static_cast<int>(std::lround(double(count) * double(n_targets) / double(of)));
  if (k < 1 || k > n_targets) {
    throw ConfigError(std::string("synergy.") + key + ": " + std::to_string(count) +
                      (of > 0 ? std::string(" of ") + std::to_string(of) + " (\"" + of_key + "\")" : std::string()) +
                      " gives " + std::to_string(k) + " for data with " + std::to_string(n_targets) +
                      " encoded targets; it must be in 1.." + std::to_string(n_targets));
  }
  return k;
}
}  // namespace

int SynergyConfig::resolve_components(int n_targets) const {
  return scaled_count(components, components_of, n_targets, "components", "components_of");
}

int SynergyConfig::resolve_latent(int n_targets) const {
  return scaled_count(latent, latent_of, n_targets, "latent", "latent_of");
}

}  // namespace handretarget
