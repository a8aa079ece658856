#include "handretarget/train/trainer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>

#include "handretarget/core/errors.h"
#include "handretarget/core/parallel.h"
#include "handretarget/core/ops/reduce.h"
#include "handretarget/core/random.h"
#include "handretarget/data/dataset.h"
#include "handretarget/data/filter.h"
#include "handretarget/core/atomic_file.h"
#include "handretarget/train/baseline.h"
#include "handretarget/train/losses.h"
#include "handretarget/train/metrics.h"
#include "handretarget/io/sha256.h"
#include "handretarget/train/synergy_training.h"

namespace handretarget {

namespace {

using Clock = std::chrono::steady_clock;
// The data layer's row-index type (dataset.h, split.h); not Eigen::Index, which is long long on
// Windows (LLP64) where long is 32 bits.
using Indices = std::vector<long>;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

void shuffle(Indices& v, Rng& rng) {
  for (std::size_t i = v.size(); i > 1; --i) {
    std::swap(v[i - 1], v[static_cast<std::size_t>(rng.below(i))]);
  }
}

Eigen::MatrixXd take_rows(const Eigen::MatrixXd& m, const Indices& idx) {
  Eigen::MatrixXd out(static_cast<Index>(idx.size()), m.cols());
  for (std::size_t i = 0; i < idx.size(); ++i) out.row(static_cast<Index>(i)) = m.row(idx[i]);
  return out;
}

// Rows where every angle column's |z| < threshold, with mean/std from the reference rows.
std::vector<char> zscore_mask_with(const Eigen::MatrixXd& reference, const Eigen::MatrixXd& rows,
                                   double threshold) {
  const Eigen::RowVectorXd mu = reference.colwise().mean();
  const Eigen::RowVectorXd sd =
      ((reference.rowwise() - mu).array().square().colwise().mean()).sqrt().matrix();
  std::vector<char> keep(static_cast<std::size_t>(rows.rows()), 1);
  for (Index i = 0; i < rows.rows(); ++i) {
    for (Index j = 0; j < rows.cols(); ++j) {
      // A constant column never drops a row (scipy's zscore would give NaN there).
      if (sd(j) > 0 && std::abs(rows(i, j) - mu(j)) / sd(j) >= threshold) {
        keep[static_cast<std::size_t>(i)] = 0;
        break;
      }
    }
  }
  return keep;
}

Indices filter_indices(const Indices& idx, const std::vector<char>& keep) {
  Indices out;
  for (std::size_t i = 0; i < idx.size(); ++i) {
    if (keep[i]) out.push_back(idx[i]);
  }
  return out;
}

// Consecutive rows of one recording share a segment id, so smoothness compares real frames.
std::vector<int> segments_of(const Dataset& d, const Indices& idx) {
  std::vector<int> seg(idx.size());
  int id = 0;
  for (std::size_t i = 0; i < idx.size(); ++i) {
    if (i > 0) {
      const Index a = idx[i - 1], b = idx[i];
      const bool consecutive = d.file_index[static_cast<std::size_t>(a)] ==
                                   d.file_index[static_cast<std::size_t>(b)] &&
                               d.row_in_file[static_cast<std::size_t>(b)] ==
                                   d.row_in_file[static_cast<std::size_t>(a)] + 1;
      if (!consecutive) ++id;
    }
    seg[i] = id;
  }
  return seg;
}

RowVector loss_weights(const TargetEncoding& enc, const TrainConfig& c) {
  const auto names = enc.column_names();
  RowVector w = RowVector::Ones(static_cast<Index>(names.size()));
  if (c.loss == "weighted_mse") {
    for (std::size_t i = 0; i < names.size(); ++i) {
      const std::string& n = names[i];
      if (n.size() > 4 && n.compare(n.size() - 4, 4, ".sin") == 0) {
        w(static_cast<Index>(i)) = static_cast<float>(c.sin_weight);
      }
    }
  }
  return w;
}

// Mean loss over rows in batches (no graph): the figure the selection and the reports use.
double batched_loss(const TrainedModel& m, const Matrix& x, const Matrix& y, const TrainingLoss& loss) {
  if (x.rows() == 0) return 0.0;
  // In scaled target space for every synergy mode (pca-output outputs are components).
  return loss.evaluate(m.outputs_to_scaled(m.predict_outputs(x.cast<double>())).cast<float>(), y);
}

nlohmann::json file_records(const std::vector<std::string>& paths) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& p : paths) {
    nlohmann::json rec = {{"path", p}};
    try {
      const std::string bytes = read_file(p);
      rec["sha256"] = sha256_hex(bytes);
      rec["bytes"] = bytes.size();
    } catch (const IoError&) {
      rec["sha256"] = nullptr;
    }
    out.push_back(rec);
  }
  return out;
}

nlohmann::json metrics_for(const TrainedModel& m, const Eigen::MatrixXd& inputs,
                           const Eigen::MatrixXd& angles, const std::vector<int>& segment,
                           const RowVector& w) {
  const Matrix out = m.predict_outputs(inputs);
  const Eigen::MatrixXd pred_scaled = m.outputs_to_scaled(out);
  const Eigen::MatrixXd true_scaled = m.angles_to_scaled(angles);
  const Eigen::ArrayXXd d2 = (pred_scaled - true_scaled).array().square();
  const double n = static_cast<double>(std::max<Index>(1, d2.size()));
  const Eigen::MatrixXd pred_angles = m.scaled_to_angles(pred_scaled);
  nlohmann::json j = angle_metrics_json(angle_metrics(pred_angles, angles, segment), m.layout);
  j["test_mse"] = d2.sum() / n;
  j["test_wmse"] = (d2.rowwise() * w.cast<double>().array()).sum() / n;
  return j;
}

}  // namespace

TrainResult train_model(const TrainConfig& c, const std::vector<Recording>& train,
                        const std::vector<Recording>& test, const TrainOptions& options) {
  if (train.empty()) throw ConfigError("train: no training recordings given");
  const HandLayout layout = train.front().layout;
  for (const auto& r : test) {
    if (!(r.layout == layout)) {
      throw ConfigError("train: test file " + r.source + " has fingers " + r.layout.letters() +
                        " but the training files have " + layout.letters());
    }
  }
  const bool by_file = !test.empty();
  const bool published_stats = c.statistics == "all";

  // Windows first (so a sample's history is its real neighbours), then split and filter rows.
  Dataset all = make_windows(train, c.context);
  Dataset test_set = by_file ? make_windows(test, c.context) : Dataset{};
  const Index n_all = all.inputs.rows();
  std::vector<char> keep_all(static_cast<std::size_t>(n_all), 1);
  if (c.filter && published_stats) {
    // Published: each file filtered by its own statistics before any split.
    Index at = 0;
    for (const auto& r : train) {
      const auto mask = zscore_keep_mask(r.angles, c.zscore_threshold);
      for (std::size_t i = 0; i < mask.size(); ++i) keep_all[static_cast<std::size_t>(at) + i] = mask[i];
      at += r.rows();
    }
  }
  Rng split_rng(c.split_seed);
  Indices train_idx, val_idx, test_idx;
  if (by_file) {
    for (Index i = 0; i < n_all; ++i) {
      if (keep_all[static_cast<std::size_t>(i)]) train_idx.push_back(i);
    }
  } else if (c.split == "random") {
    Indices idx;
    for (Index i = 0; i < n_all; ++i) {
      if (keep_all[static_cast<std::size_t>(i)]) idx.push_back(i);
    }
    shuffle(idx, split_rng);
    const auto n_test = static_cast<std::size_t>(std::llround(c.test_fraction * double(idx.size())));
    test_idx.assign(idx.begin(), idx.begin() + static_cast<std::ptrdiff_t>(n_test));
    train_idx.assign(idx.begin() + static_cast<std::ptrdiff_t>(n_test), idx.end());
    std::sort(test_idx.begin(), test_idx.end());
  } else {  // time: the last test_fraction of every recording is the test block
    for (Index i = 0; i < n_all; ++i) {
      if (!keep_all[static_cast<std::size_t>(i)]) continue;
      const auto f = static_cast<std::size_t>(all.file_index[static_cast<std::size_t>(i)]);
      const double pos = double(all.row_in_file[static_cast<std::size_t>(i)]) / double(train[f].rows());
      (pos >= 1.0 - c.test_fraction ? test_idx : train_idx).push_back(i);
    }
  }
  if (c.selection == "validation") {
    if (c.split == "time" && !by_file) {
      // The block just before each test block, so validation is as "future" as the test.
      Indices rest;
      for (Index i : train_idx) {
        const auto f = static_cast<std::size_t>(all.file_index[static_cast<std::size_t>(i)]);
        const double pos = double(all.row_in_file[static_cast<std::size_t>(i)]) / double(train[f].rows());
        const double train_end = 1.0 - c.test_fraction;
        (pos >= train_end - c.validation_fraction * train_end ? val_idx : rest).push_back(i);
      }
      train_idx = rest;
    } else {
      shuffle(train_idx, split_rng);
      const auto n_val =
          static_cast<std::size_t>(std::llround(c.validation_fraction * double(train_idx.size())));
      val_idx.assign(train_idx.begin(), train_idx.begin() + static_cast<std::ptrdiff_t>(n_val));
      train_idx.erase(train_idx.begin(), train_idx.begin() + static_cast<std::ptrdiff_t>(n_val));
      std::sort(val_idx.begin(), val_idx.end());
    }
    std::sort(train_idx.begin(), train_idx.end());
  }
  std::size_t dropped_train = 0, dropped_test = 0;
  if (c.filter && !published_stats) {
    const Eigen::MatrixXd ref = take_rows(all.angles, train_idx);
    const std::size_t before = train_idx.size() + val_idx.size();
    train_idx = filter_indices(train_idx, zscore_mask_with(ref, ref, c.zscore_threshold));
    val_idx = filter_indices(val_idx, zscore_mask_with(ref, take_rows(all.angles, val_idx), c.zscore_threshold));
    dropped_train = before - train_idx.size() - val_idx.size();
    if (c.filter_test == "always" || (c.filter_test == "auto" && !by_file)) {
      if (by_file) {
        Indices t(static_cast<std::size_t>(test_set.inputs.rows()));
        std::iota(t.begin(), t.end(), Index{0});
        const auto keep = zscore_mask_with(ref, test_set.angles, c.zscore_threshold);
        const Indices kept = filter_indices(t, keep);
        dropped_test = t.size() - kept.size();
        test_set = subset(test_set, kept);
      } else {
        const std::size_t b = test_idx.size();
        test_idx = filter_indices(test_idx, zscore_mask_with(ref, take_rows(all.angles, test_idx), c.zscore_threshold));
        dropped_test = b - test_idx.size();
      }
    }
  } else if (c.filter) {
    dropped_train = static_cast<std::size_t>(std::count(keep_all.begin(), keep_all.end(), 0));
  }
  if (!by_file) test_set = subset(all, test_idx);
  if (train_idx.size() < static_cast<std::size_t>(c.batch_size) || test_set.inputs.rows() == 0) {
    throw ConfigError("train: after splitting and filtering there are " +
                      std::to_string(train_idx.size()) + " training and " +
                      std::to_string(test_set.inputs.rows()) +
                      " test rows; give more data or a smaller batch_size");
  }
  const Dataset train_set = subset(all, train_idx);
  const Dataset val_set = subset(all, val_idx);

  // Encoding and scaler from training rows (published: all rows of the random split).
  TrainedModel m;
  m.layout = layout;
  m.encoding = make_encoding(layout, c.encoding);
  m.encoding->fit(train_set.angles);
  const Eigen::MatrixXd enc_train = m.encoding->encode(train_set.angles);
  if (published_stats) {
    Eigen::MatrixXd both(enc_train.rows() + test_set.angles.rows() + val_set.angles.rows(), enc_train.cols());
    both << enc_train, m.encoding->encode(test_set.angles), m.encoding->encode(val_set.angles);
    m.scaler.fit(both);
  } else {
    m.scaler.fit(enc_train);
  }
  // PCA / autoencoder synergies, fitted on the scaled training targets (train/synergy_training.h).
  const SynergyObjective synergy(c.synergy, m, m.scaler.transform(enc_train), m.angles_to_scaled(val_set.angles));
  ModelIo io;
  io.frame_inputs = kGloveInputs;
  io.context = c.context;
  io.outputs = synergy.model_outputs(m.encoding->n_encoded());
  io.finger_sizes = m.encoding->finger_sizes();
  m.model = make_model(synergy.model_options(c.model), io, c.seed);
  m.preprocessing = {{"filter", c.filter},
                     {"zscore_threshold", c.zscore_threshold},
                     {"context", c.context},
                     {"statistics", c.statistics}};

  const RowVector w = loss_weights(*m.encoding, c);
  const TrainingLoss loss_fn(c, *m.encoding, m.scaler);
  const Matrix x_train = train_set.inputs.cast<float>();
  const Matrix y_train = synergy.targets(m.scaler.transform(enc_train)).cast<float>();
  const bool select_on_test = c.selection == "test";
  const Dataset& sel_set = select_on_test ? test_set : val_set;
  const Matrix x_sel = sel_set.inputs.cast<float>();
  const Matrix y_sel = m.angles_to_scaled(sel_set.angles).cast<float>();

  Adam adam(m.model->parameters(), c.adam);
  ReduceLROnPlateau plateau(c.plateau);
  Rng shuffle_rng(c.seed ^ 0x5deece66dULL);
  auto state = m.model->named_state();
  std::vector<Matrix> best_state;
  double best_loss = std::numeric_limits<double>::infinity();
  int best_epoch = 0;

  TrainResult result;
  const Index n = x_train.rows();
  const Index bs = c.batch_size;
  Indices order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), Index{0});
  Matrix xb, yb;
  double train_seconds_total = 0.0;
  const auto run_start = Clock::now();
  // training.threads: products and Adam split over this many threads (deterministic per count).
  ScopedThreads threads(c.threads);
  for (int epoch = 1; epoch <= c.epochs; ++epoch) {
    const auto t0 = Clock::now();
    m.model->train();
    shuffle(order, shuffle_rng);
    double loss_sum = 0.0;
    Index seen = 0;
    for (Index s = 0; s < n; s += bs) {
      const Index b = std::min(bs, n - s);
      if (b < 2) break;  // BatchNorm cannot train on one row; that row waits for the next epoch
      xb.resize(b, x_train.cols());
      yb.resize(b, y_train.cols());
      for (Index i = 0; i < b; ++i) {
        xb.row(i) = x_train.row(order[static_cast<std::size_t>(s + i)]);
        yb.row(i) = y_train.row(order[static_cast<std::size_t>(s + i)]);
      }
      adam.zero_grad();
      Tensor pred = m.model->forward(Tensor(xb));
      Tensor loss = synergy.loss(pred, Tensor(yb), std::cref(loss_fn));
      const float lv = loss.item();
      if (!std::isfinite(lv)) {
        throw TrainingError("epoch " + std::to_string(epoch) + ", batch " + std::to_string(s / bs + 1) +
                            ": the training loss is " + std::to_string(lv) +
                            (best_epoch > 0 && !options.out_path.empty()
                                 ? "; the best model so far (epoch " + std::to_string(best_epoch) +
                                       ") is saved in " + options.out_path
                                 : std::string()) +
                            ". Try a lower lr.");
      }
      loss.backward();
      adam.step();
      loss_sum += double(lv) * double(b);
      seen += b;
    }
    const double train_s = seconds_since(t0);
    train_seconds_total += epoch > 1 || c.epochs == 1 ? train_s : 0.0;
    EpochRecord rec;
    rec.epoch = epoch;
    rec.train_loss = loss_sum / double(std::max<Index>(1, seen));
    rec.val_loss = batched_loss(m, x_sel, y_sel, loss_fn);
    rec.train_seconds = train_s;
    if (!std::isfinite(rec.val_loss)) {
      throw TrainingError("epoch " + std::to_string(epoch) + ": the selection loss is not finite");
    }
    if (rec.val_loss < best_loss) {
      best_loss = rec.val_loss;
      best_epoch = epoch;
      rec.improved = true;
      best_state.clear();
      for (auto& [name, value] : state) best_state.push_back(*value);
      if (!options.out_path.empty()) {
        m.training = {{"best_epoch", best_epoch}, {"best_selection_loss", best_loss}, {"complete", false}};
        save_trained_model(options.out_path, m);
      }
    }
    rec.lr = adam.lr();
    adam.set_lr(plateau.step(static_cast<float>(rec.val_loss), adam.lr()));
    rec.epoch_seconds = seconds_since(t0);
    rec.eta_seconds = seconds_since(run_start) / epoch * (c.epochs - epoch);
    result.history.push_back(rec);
    if (options.progress) options.progress(rec, c.epochs);
  }
  for (std::size_t i = 0; i < state.size(); ++i) *state[i].second = best_state[i];
  m.model->eval();

  // Test figures, beside the SDK blend baseline fitted on the same training rows.
  const std::vector<int> test_segments =
      by_file || c.split == "time" ? segments_of(test_set, [&] {
        Indices t(static_cast<std::size_t>(test_set.inputs.rows()));
        std::iota(t.begin(), t.end(), Index{0});
        return t;
      }()) : std::vector<int>{};
  nlohmann::json metrics = metrics_for(m, test_set.inputs, test_set.angles, test_segments, w);
  const Index newest = kGloveInputs * (c.context - 1);
  const SdkBlendBaseline baseline = SdkBlendBaseline::fit(layout, train_set.inputs, train_set.angles, newest);
  metrics["baseline"] = angle_metrics_json(
      angle_metrics(baseline.predict(test_set.inputs, newest), test_set.angles, test_segments), layout);
  metrics["baseline"]["type"] = "weart-sdk-blend";
  const int timed_epochs = c.epochs > 1 ? c.epochs - 1 : 1;
  metrics["train_rows"] = train_idx.size();
  metrics["validation_rows"] = val_idx.size();
  metrics["dropped_outliers_train"] = dropped_train;
  metrics["dropped_outliers_test"] = dropped_test;
  metrics["s_per_epoch"] = train_seconds_total / timed_epochs;
  metrics["best_epoch"] = best_epoch;
  metrics["best_selection_loss"] = best_loss;
  metrics["selection"] = c.selection;
  metrics["split"] = by_file ? "files" : c.split;
  metrics["model"] = m.model->kind();
  metrics["encoding"] = m.encoding->name();
  metrics["context"] = c.context;
  metrics["epochs"] = c.epochs;
  metrics["seed"] = c.seed;
  metrics["parameters"] = m.model->parameter_count();
  metrics["synergy"] = synergy.report();
  nlohmann::json curve = nlohmann::json::array();
  for (const auto& h : result.history) {
    curve.push_back({{"epoch", h.epoch}, {"lr", h.lr}, {"train_loss", h.train_loss}, {"val_loss", h.val_loss}});
  }
  metrics["history"] = curve;

  nlohmann::json meta;
  meta["config"] = c.to_json();
  meta["train_files"] = file_records(options.train_paths);
  meta["test_files"] = file_records(options.test_paths);
  meta["best_epoch"] = best_epoch;
  meta["complete"] = true;
  nlohmann::json figures = metrics;
  figures.erase("history");
  figures.erase("mae_deg_per_joint");
  figures["baseline"].erase("mae_deg_per_joint");
  meta["figures"] = figures;
  meta["seed"] = c.seed;
#if defined(__clang__)
  meta["compiler"] = std::string("clang ") + __clang_version__;
#elif defined(__GNUC__)
  meta["compiler"] = std::string("gcc ") + __VERSION__;
#endif
  m.training = meta;
  if (!options.out_path.empty()) save_trained_model(options.out_path, m);
  result.metrics = std::move(metrics);
  result.model = std::move(m);
  return result;
}

nlohmann::json evaluate_model(const TrainedModel& model, const std::vector<Recording>& recordings,
                              double zscore_threshold) {
  for (const auto& r : recordings) {
    if (!(r.layout == model.layout)) {
      throw ConfigError("eval: " + r.source + " has fingers " + r.layout.letters() +
                        " but the model was trained on " + model.layout.letters());
    }
  }
  Dataset d = make_windows(recordings, model.context());
  std::size_t dropped = 0;
  if (zscore_threshold > 0) {
    Indices kept;
    Index at = 0;
    for (const auto& r : recordings) {
      const auto mask = zscore_keep_mask(r.angles, zscore_threshold);
      for (std::size_t i = 0; i < mask.size(); ++i) {
        if (mask[i]) kept.push_back(at + static_cast<Index>(i));
      }
      at += r.rows();
    }
    dropped = static_cast<std::size_t>(d.inputs.rows()) - kept.size();
    d = subset(d, kept);
  }
  Indices all(static_cast<std::size_t>(d.inputs.rows()));
  std::iota(all.begin(), all.end(), Index{0});
  TrainConfig defaults;
  const RowVector w = loss_weights(*model.encoding, defaults);
  nlohmann::json j = metrics_for(model, d.inputs, d.angles, segments_of(d, all), w);
  j["dropped_outliers"] = dropped;
  return j;
}

}  // namespace handretarget
