#include "handretarget/train/synergy_training.h"

#include <cmath>

#include "handretarget/core/errors.h"
#include "handretarget/core/ops/elementwise.h"
#include "handretarget/core/ops/reduce.h"
#include "handretarget/core/json_reader.h"
#include "handretarget/models/model.h"
#include "handretarget/train/epoch_loop.h"
#include "handretarget/train/optimizer.h"

namespace handretarget {

namespace {

double mean_reconstruction_loss(const Autoencoder& ae, const Matrix& x) {
  if (x.rows() == 0) return 0.0;
  NoGradGuard no_grad;
  constexpr Index kBatch = 2048;
  double sum = 0.0;
  for (Index s = 0; s < x.rows(); s += kBatch) {
    const Index n = std::min(kBatch, x.rows() - s);
    const Matrix xb = x.middleRows(s, n);
    const Matrix r = ae.forward(Tensor(xb)).value();
    sum += (r - xb).cast<double>().array().square().sum();
  }
  return sum / double(x.size());
}

}  // namespace

AutoencoderTrainResult train_autoencoder(Autoencoder& ae, const Matrix& train, const Matrix& val,
                                         const SynergyConfig& config) {
  if (train.cols() != ae.options().in) {
    throw ShapeError("train_autoencoder: data is " + Shape{train.rows(), train.cols()}.str() +
                     ", the autoencoder takes " + std::to_string(ae.options().in) + " columns");
  }
  if (train.rows() < 2) throw ConfigError("synergy.autoencoder: needs at least 2 training rows");
  ae.set_frozen(false);
  Adam adam(ae.parameters(), {config.ae_lr, 0.9f, 0.999f, 1e-8f, config.ae_weight_decay});
  HistoryObserver history;
  EpochLoopResult loop;
  try {
    // The same loop as the regressor's; no BatchNorm here, so a last batch of one row trains.
    loop = run_epoch_loop(
        ae, adam, train, train, [&](const Tensor& x, const Tensor& y) { return mse(ae.forward(x), y); },
        [&](double train_loss) { return val.rows() > 0 ? mean_reconstruction_loss(ae, val) : train_loss; },
        {.epochs = config.ae_epochs, .batch_size = config.ae_batch_size, .min_batch = 1,
         .shuffle_seed = config.ae_seed ^ 0xae5eedULL},
        {&history});
  } catch (const TrainingError& e) {
    throw TrainingError(std::string("synergy.autoencoder: ") + e.what() + " (synergy.autoencoder.lr)");
  }
  AutoencoderTrainResult result;
  for (const EpochRecord& r : history.history()) {
    result.train_loss.push_back(r.train_loss);
    if (val.rows() > 0) result.val_loss.push_back(r.val_loss);
  }
  result.best_epoch = loop.best_epoch;
  ae.set_frozen(true);
  return result;
}

SynergyObjective::SynergyObjective(const SynergyConfig& config, TrainedModel& m, const Eigen::MatrixXd& y_train,
                                   const Eigen::MatrixXd& y_val)
    : config_(config), mode_(config.mode) {
  const int d = static_cast<int>(y_train.cols());
  m.synergy_mode = config.mode;
  m.pca.reset();
  m.autoencoder.reset();
  if (config.uses_pca()) {
    PcaSelection sel;
    if (config.components > 0) {
      sel.n_components = config.resolve_components(d);
    } else {
      sel.variance_fraction = config.variance;
    }
    Pca p;
    p.fit(y_train, sel);
    pca_ = p;
    projection_.emplace(p);
    m.pca = p;
  } else if (mode_ == SynergyMode::kAeLatent) {
    latent_ = config.resolve_latent(d);
    AutoencoderOptions o;
    o.in = d;
    o.hidden = config.ae_hidden;
    o.latent = latent_;
    build_within_budget("synergy autoencoder", parameter_count(o), "synergy.autoencoder.hidden",
                        [&] { m.autoencoder = std::make_unique<Autoencoder>(o, config.ae_seed); });
    ae_result_ = train_autoencoder(*m.autoencoder, y_train.cast<float>(), y_val.cast<float>(), config);
    ae_ = m.autoencoder.get();
  }
  if (config.constraint) {
    const Eigen::MatrixXd t = targets(y_train);
    lo_ = t.colwise().minCoeff().cast<float>();
    hi_ = t.colwise().maxCoeff().cast<float>();
  }
}

Index SynergyObjective::model_outputs(Index n_encoded) const {
  return mode_ == SynergyMode::kPcaOutput ? pca_->n_components() : n_encoded;
}

nlohmann::json SynergyObjective::model_options(const nlohmann::json& model) const {
  nlohmann::json o = model;
  if (mode_ == SynergyMode::kPcaOutput && o.value("type", std::string("fcnn")) == "transformer") {
    const Index k = pca_->n_components();
    if (o.contains("synergy_outputs") && o["synergy_outputs"].is_number_integer() &&
        o["synergy_outputs"].get<Index>() != 0 && o["synergy_outputs"].get<Index>() != k) {
      throw ConfigError("model.synergy_outputs is " + json_excerpt(o["synergy_outputs"]) + " but synergy mode pca-output has " +
                        std::to_string(k) + " components; leave it out (it is set from synergy.components)");
    }
    o["synergy_outputs"] = k;
  }
  return o;
}

Eigen::MatrixXd SynergyObjective::targets(const Eigen::MatrixXd& scaled) const {
  return mode_ == SynergyMode::kPcaOutput ? pca_->transform(scaled) : scaled;
}

Tensor SynergyObjective::loss(const Tensor& pred, const Tensor& target, const BaseLoss& base) const {
  Tensor main;
  if (mode_ == SynergyMode::kPcaOutput) {
    main = mse(pred, target);
  } else if (mode_ == SynergyMode::kPcaLoss) {
    main = pca_space_mse(pred, target, *projection_);
  } else if (mode_ == SynergyMode::kAeLatent) {
    Tensor target_latent;
    {
      NoGradGuard no_grad;
      target_latent = ae_->encode(target).detach();
    }
    main = latent_mse(pred, target_latent, *ae_);
  } else {
    main = base(pred, target);
  }
  if (config_.alpha != 1.0) main = scale(main, static_cast<float>(config_.alpha));
  if (config_.gamma > 0) main = add(main, scale(base(pred, target), static_cast<float>(config_.gamma)));
  if (!config_.constraint) return main;
  return add(main, scale(range_constraint_loss(pred, lo_, hi_), static_cast<float>(config_.beta)));
}

SynergyReport SynergyObjective::report() const {
  SynergyReport r;
  r.mode = mode_;
  r.constraint = config_.constraint;
  r.alpha = config_.alpha;
  r.beta = config_.beta;
  r.gamma = config_.gamma;
  if (pca_) {
    r.components = pca_->n_components();
    r.explained_variance_ratio_kept = pca_->explained_variance_ratio().sum();
    const Eigen::VectorXd& v = pca_->full_variance_ratio();
    r.full_variance_ratio.assign(v.data(), v.data() + v.size());
    for (std::size_t i = 0; i < SynergyReport::kFractions.size(); ++i) {
      r.components_for[i] = pca_->components_for_fraction(SynergyReport::kFractions[i] / 100.0);
    }
  }
  if (ae_) {
    r.latent = latent_;
    r.autoencoder = ae_result_;
  }
  return r;
}

nlohmann::json SynergyReport::to_json() const {
  nlohmann::json j = {{"mode", enum_name(mode, kSynergyModeNames)}, {"constraint", constraint}, {"alpha", alpha},
                      {"beta", beta}, {"gamma", gamma}};
  if (components > 0) {
    j["components"] = components;
    j["explained_variance_ratio_kept"] = explained_variance_ratio_kept;
    j["full_variance_ratio"] = full_variance_ratio;
    for (std::size_t i = 0; i < kFractions.size(); ++i) {
      j["components_for_" + std::to_string(kFractions[i])] = components_for[i];
    }
  }
  if (latent > 0) {
    j["latent"] = latent;
    j["autoencoder_epochs"] = autoencoder.train_loss.size();
    j["autoencoder_best_epoch"] = autoencoder.best_epoch;
    j["autoencoder_train_loss"] = autoencoder.train_loss;
    j["autoencoder_val_loss"] = autoencoder.val_loss;
  }
  return j;
}

}  // namespace handretarget
