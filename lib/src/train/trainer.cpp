#include "handretarget/train/trainer.h"

#include <algorithm>
#include <cstdio>
#include <new>
#include <optional>

#include "handretarget/core/errors.h"
#include "handretarget/core/parallel.h"
#include "handretarget/data/dataset.h"
#include "handretarget/data/pipeline.h"
#include "handretarget/io/atomic_file.h"
#include "handretarget/io/model_checkpoint.h"
#include "handretarget/io/sha256.h"
#include "handretarget/train/augment.h"
#include "handretarget/train/baseline.h"
#include "handretarget/train/epoch_loop.h"
#include "handretarget/train/losses.h"
#include "handretarget/train/lr_schedule.h"
#include "handretarget/train/metrics.h"
#include "handretarget/train/synergy_training.h"
#include "handretarget/train/weight_average.h"

namespace handretarget {

std::vector<int> segments_of(const Dataset& d) {
  std::vector<int> seg(static_cast<std::size_t>(d.size()));
  int id = 0;
  for (std::size_t i = 1; i < seg.size(); ++i) {
    const bool consecutive = d.file_index[i] == d.file_index[i - 1] && d.row_in_file[i] == d.row_in_file[i - 1] + 1;
    if (!consecutive) ++id;
    seg[i] = id;
  }
  return seg;
}

namespace {

// ---- Step 1-2: windows -> split -> outlier filter (data/pipeline.h), as the config plans them.

struct PreparedData {
  HandLayout layout;
  bool by_file = false;
  Dataset train, val, test;
  std::size_t dropped_train = 0, dropped_test = 0;
};

RowPlan training_plan(const TrainConfig& c, bool by_file) {
  RowPlan plan;
  plan.context = c.context;
  SplitOptions& so = plan.split.emplace();
  so.mode = by_file ? SplitMode::kFiles : c.split;
  so.test_fraction = c.test_fraction;
  so.val_fraction = c.selection == Selection::kValidation ? c.validation_fraction : 0.0;
  so.seed = c.split_seed;
  plan.filter.enabled = c.filter;
  plan.filter.threshold = c.zscore_threshold;
  // Published statistics: each file filtered by its own statistics before any split.
  plan.filter.statistics =
      c.statistics == Statistics::kAll ? FilterStatistics::kPerRecording : FilterStatistics::kTrainingRows;
  plan.filter.test_rows = c.filter_test == FilterTest::kAlways || (c.filter_test == FilterTest::kAuto && !by_file);
  return plan;
}

PreparedData prepare_data(const TrainConfig& c, const std::vector<Recording>& train,
                          const std::vector<Recording>& test) {
  if (train.empty()) throw ConfigError("train: no training recordings given");
  PreparedData p;
  p.layout = train.front().layout;
  for (const auto& r : test) {
    if (!(r.layout == p.layout)) {
      throw ConfigError("train: test file " + r.source + " has fingers " + r.layout.letters() +
                        " but the training files have " + p.layout.letters());
    }
  }
  p.by_file = !test.empty();
  PreparedRows rows = prepare_rows(train, test, training_plan(c, p.by_file));
  // Figures over no rows would read as perfect scores, and a selection on no rows would keep
  // epoch 1: refused, with what removed the rows.
  const bool published_stats = c.statistics == Statistics::kAll;
  const bool no_val = c.selection == Selection::kValidation && rows.val.size() == 0;
  if (rows.train.size() < c.batch_size || rows.test.size() == 0 || no_val) {
    std::string why = "the training files give " + std::to_string(rows.windows) + " rows" +
                      (p.by_file ? ", the test files " + std::to_string(rows.test_windows) : "");
    if (c.filter && published_stats) why += "; the outlier filter (published statistics) dropped " +
                                            std::to_string(rows.dropped_train) + " before the split";
    why += "; the split gave " + std::to_string(rows.split_train) + " training, " + std::to_string(rows.split_val) +
           " validation and " + std::to_string(rows.split_test) + " test rows";
    if (c.filter && !published_stats) {
      why += "; the outlier filter (z > " + format_number(c.zscore_threshold) + ") then dropped " +
             std::to_string(rows.dropped_train) + " training/validation and " + std::to_string(rows.dropped_test) +
             " test rows";
    }
    throw ConfigError("train: after splitting and filtering there are " + std::to_string(rows.train.size()) +
                      " training, " + std::to_string(rows.val.size()) + " validation and " +
                      std::to_string(rows.test.size()) + " test rows; it needs at least " +
                      std::to_string(c.batch_size) + " training (training.batch_size), 1 test" +
                      (c.selection == Selection::kValidation ? " and 1 validation" : "") + " row (" + why +
                      "); give more data, a smaller batch_size, larger split fractions or a larger "
                      "data.zscore_threshold");
  }
  p.train = std::move(rows.train);
  p.val = std::move(rows.val);
  p.test = std::move(rows.test);
  p.dropped_train = static_cast<std::size_t>(rows.dropped_train);
  p.dropped_test = static_cast<std::size_t>(rows.dropped_test);
  return p;
}

// ---- Step 3: fit the preprocessing (encoding, scaler) on the training part.

TrainedModel fit_preprocessing(const TrainConfig& c, const PreparedData& d) {
  TrainedModel m;
  m.layout = d.layout;
  m.encoding = make_encoding(d.layout, c.encoding);
  m.encoding->fit(d.train.angles);
  const Eigen::MatrixXd enc_train = m.encoding->encode(d.train.angles);
  if (c.statistics == Statistics::kAll) {
    // Published: the scaler sees every row of the random split.
    Eigen::MatrixXd both(enc_train.rows() + d.test.angles.rows() + d.val.angles.rows(), enc_train.cols());
    both << enc_train, m.encoding->encode(d.test.angles), m.encoding->encode(d.val.angles);
    m.scaler.fit(both);
  } else {
    m.scaler.fit(enc_train);
  }
  m.preprocessing = {{"filter", c.filter},
                     {"zscore_threshold", c.zscore_threshold},
                     {"context", c.context},
                     {"statistics", enum_name(c.statistics, kStatisticsNames)}};
  return m;
}

// ---- Step 5: build the model (its output count depends on the synergy mode).

void build_model(const TrainConfig& c, const SynergyObjective& synergy, TrainedModel& m) {
  ModelIo io;
  io.frame_inputs = kGloveInputs;
  io.context = c.context;
  io.outputs = synergy.model_outputs(m.encoding->n_encoded());
  io.finger_sizes = m.encoding->finger_sizes();
  m.model = make_model(synergy.model_options(c.model), io, c.seed);
}

// ---- Step 6 writes through this observer, step 8 through write_final: every model file the
// run writes goes through these two functions.

class ModelFileWriter : public EpochObserver {
 public:
  ModelFileWriter(std::string path, TrainedModel& m) : path_(std::move(path)), m_(m) {}
  // On every improvement the best model so far, marked incomplete, to path + ".partial" (the
  // loop has just made the model hold that epoch's weights); path itself is left alone.
  void on_epoch_end(const EpochRecord& r, int) override {
    if (path_.empty() || !r.improved) return;
    m_.training = {{"best_epoch", r.epoch}, {"best_selection_loss", r.val_loss}, {"complete", false}};
    save_partial_model(path_, m_);
    saved_epoch_ = r.epoch;
  }
  // The finished model (best weights restored, training metadata complete) to path; the
  // .partial checkpoint is removed.
  void write_final() const {
    if (!path_.empty()) save_finished_model(path_, m_);
  }
  // For an error message: where the best model so far is, if one was written.
  std::string saved_note() const {
    if (saved_epoch_ == 0) return "";
    return "; the best model so far (epoch " + std::to_string(saved_epoch_) + ") is saved in " + partial_model_path(path_);
  }

 private:
  std::string path_;
  TrainedModel& m_;
  int saved_epoch_ = 0;
};

// ---- Step 7: evaluate on the test rows, beside the SDK blend baseline.

// Mean loss over rows in batches (no graph): the figure the selection and the reports use.
double batched_loss(const TrainedModel& m, const Matrix& x, const Matrix& y, const TrainingLoss& loss) {
  if (x.rows() == 0) return 0.0;
  // In scaled target space for every synergy mode (pca-output outputs are components).
  return loss.evaluate(m.outputs_to_scaled(m.predict_outputs(x.cast<double>())).cast<float>(), y);
}

// The figures of predictions given both as scaled targets (for the MSEs) and as angles.
ModelFigures figures_of_predictions(const TrainedModel& m, const Eigen::MatrixXd& pred_scaled,
                                    const Eigen::MatrixXd& pred_angles, const Eigen::MatrixXd& angles,
                                    const std::vector<int>& segment, const RowVector& w) {
  const Eigen::ArrayXXd d2 = (pred_scaled - m.angles_to_scaled(angles)).array().square();
  const double n = static_cast<double>(std::max<Index>(1, d2.size()));
  ModelFigures f;
  f.angles = angle_metrics(pred_angles, angles, segment);
  f.poses = pose_metrics(m.layout, pred_angles, angles);
  f.test_mse = d2.sum() / n;
  f.test_wmse = (d2.rowwise() * w.cast<double>().array()).sum() / n;
  return f;
}

ModelFigures figures_of(const TrainedModel& m, const Eigen::MatrixXd& inputs, const Eigen::MatrixXd& angles,
                        const std::vector<int>& segment, const RowVector& w) {
  // One decode serves the angle and the position figures.
  const Eigen::MatrixXd pred_scaled = m.outputs_to_scaled(m.predict_outputs(inputs));
  return figures_of_predictions(m, pred_scaled, m.scaled_to_angles(pred_scaled), angles, segment, w);
}

void evaluate_test(const TrainConfig& c, const PreparedData& d, const TrainedModel& m, const TrainingLoss& loss,
                   TrainReport& report) {
  // Consecutive frames only in by-file and time splits; a random split's rows are scattered.
  const std::vector<int> segments =
      d.by_file || c.split == SplitMode::kTime ? segments_of(d.test) : std::vector<int>{};
  report.test = figures_of(m, d.test.inputs, d.test.angles, segments, loss.mse_weights());
  const Index newest = kGloveInputs * (c.context - 1);
  const SdkBlendBaseline baseline = SdkBlendBaseline::fit(d.layout, d.train.inputs, d.train.angles, newest);
  const Eigen::MatrixXd base_angles = baseline.predict(d.test.inputs, newest);
  report.baseline = angle_metrics(base_angles, d.test.angles, segments);
  report.baseline_poses = pose_metrics(d.layout, base_angles, d.test.angles);
}

// ---- Step 8: the training record the model file carries.

}  // namespace

nlohmann::json file_records(const std::vector<std::string>& paths, const std::vector<Recording>& loaded) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& p : paths) {
    nlohmann::json rec = {{"path", p}};
    const auto it = std::find_if(loaded.begin(), loaded.end(),
                                 [&](const Recording& r) { return r.source == p && !r.source_sha256.empty(); });
    if (it != loaded.end()) {
      rec["sha256"] = it->source_sha256;
      rec["bytes"] = it->source_bytes;
    } else {
      try {
        // Any kind of file (a recording, a base model): bounded by the largest of them.
        const std::string bytes = read_file(p, ReadLimit{"a file the lineage records", 2ull << 30, 0});
        rec["sha256"] = sha256_hex(bytes);
        rec["bytes"] = bytes.size();
      } catch (const IoError&) {
        rec["sha256"] = nullptr;
      }
    }
    out.push_back(rec);
  }
  return out;
}

namespace {

nlohmann::json training_record(const TrainConfig& c, const TrainOptions& options, const nlohmann::json& metrics,
                               const std::vector<Recording>& train, const std::vector<Recording>& test) {
  nlohmann::json meta;
  meta["config"] = c.to_json();
  meta["train_files"] = file_records(options.train_paths, train);
  meta["test_files"] = file_records(options.test_paths, test);
  meta["best_epoch"] = metrics["best_epoch"];
  meta["complete"] = true;
  // The headline figures; the per-angle lists and the curve stay in the metrics file.
  nlohmann::json figures = metrics;
  figures.erase("history");
  for (const char* key : {"mae_deg_per_angle", "mae_deg_per_joint"}) {
    figures.erase(key);
    figures["baseline"].erase(key);
  }
  meta["figures"] = figures;
  meta["seed"] = c.seed;
#if defined(__clang__)
  meta["compiler"] = std::string("clang ") + __clang_version__;
#elif defined(__GNUC__)
  meta["compiler"] = std::string("gcc ") + __VERSION__;
#endif
  return meta;
}

TrainResult run_training(const TrainConfig& c, const std::vector<Recording>& train,
                         const std::vector<Recording>& test, const TrainOptions& options) {
  const PreparedData data = prepare_data(c, train, test);
  TrainedModel m = fit_preprocessing(c, data);
  // Step 4, the synergy pre-training: PCA fitted, or the autoencoder trained, on the scaled
  // training targets (train/synergy_training.h). It also supplies the loss below.
  const SynergyObjective synergy(c.synergy, m, m.angles_to_scaled(data.train.angles),
                                 m.angles_to_scaled(data.val.angles));
  build_model(c, synergy, m);

  // Step 6: the epoch loop, on the training rows, selecting on validation (or test) rows.
  const TrainingLoss loss_fn(c, *m.encoding, m.scaler);
  const Matrix x_train = data.train.inputs.cast<float>();
  const Matrix y_train = synergy.targets(m.angles_to_scaled(data.train.angles)).cast<float>();
  const Dataset& sel_set = c.selection == Selection::kTest ? data.test : data.val;
  const Matrix x_sel = sel_set.inputs.cast<float>();
  const Matrix y_sel = m.angles_to_scaled(sel_set.angles).cast<float>();
  Adam adam(m.model->parameters(), c.adam);
  ModelFileWriter writer(options.out_path, m);
  PlateauObserver plateau(adam, c.plateau);
  EarlyStopObserver early_stop(c.early_stop_patience);
  HistoryObserver history;
  ProgressObserver progress(options.progress);
  // training.threads: products and Adam split over this many threads (deterministic per count);
  // the evaluation below runs under the same count.
  ScopedThreads threads(c.threads);
  // training.ema_decay: the average is selected on and written (the writer runs before the
  // restore observer, which is last); training continues from the raw weights.
  std::optional<WeightEma> ema;
  if (c.ema_decay > 0) ema.emplace(*m.model, c.ema_decay);
  std::optional<EmaRestoreObserver> ema_restore;
  // training.schedule: the plateau decay or the cosine; either sets the next epoch's rate.
  CosineObserver cosine(adam, c.adam.lr, c.epochs, c.warmup_epochs);
  EpochObserver* schedule = &plateau;
  if (c.schedule == Schedule::kCosine) {
    adam.set_lr(cosine_warmup_lr(c.adam.lr, 1, c.epochs, c.warmup_epochs));
    schedule = &cosine;
  }
  std::vector<EpochObserver*> observers = {&writer, schedule, &early_stop, &history, &progress};
  if (ema) observers.push_back(&ema_restore.emplace(*ema));
  // training.augment: its own stream, so turning it on does not move the shuffle or the dropout.
  InputAugmenter augment(c.augment, kGloveInputs, c.seed ^ 0xa0c3e47ULL);
  // Every loss the config can select is a mean over the batch's rows (weighted MSE, MSE and the
  // geodesic losses average per-row terms; the synergy losses are MSEs of per-row projections or
  // of the frozen encoder's per-row latents, and the range constraint a mean of per-row
  // penalties; alpha, beta and gamma combine them linearly), so steps may run data-parallel.
  EpochLoopOptions loop_options{.epochs = c.epochs, .batch_size = c.batch_size, .min_batch = 2,
                                .shuffle_seed = c.seed ^ 0x5deece66dULL, .row_mean_loss = true};
  if (ema) loop_options.after_step = [&] { ema->update(); };
  if (c.augment.enabled()) loop_options.prepare_inputs = [&](Matrix& x) { x = augment.apply(x); };
  EpochLoopResult loop;
  try {
    loop = run_epoch_loop(
        *m.model, adam, x_train, y_train,
        [&](const Tensor& x, const Tensor& y) { return synergy.loss(m.model->forward(x), y, std::cref(loss_fn)); },
        [&](double) {
          if (ema) ema->apply();
          return batched_loss(m, x_sel, y_sel, loss_fn);
        },
        loop_options, observers);
  } catch (const TrainingError& e) {
    throw TrainingError(e.what() + writer.saved_note());
  }

  // Step 7: test figures.
  TrainResult result;
  TrainReport& report = result.report;
  evaluate_test(c, data, m, loss_fn, report);
  report.train_rows = data.train.size();
  report.validation_rows = data.val.size();
  report.dropped_outliers_train = static_cast<long>(data.dropped_train);
  report.dropped_outliers_test = static_cast<long>(data.dropped_test);
  report.s_per_epoch = loop.train_seconds / loop.timed_epochs;
  report.best_epoch = loop.best_epoch;
  report.best_selection_loss = loop.best_loss;
  report.selection = c.selection;
  report.split = data.by_file ? SplitMode::kFiles : c.split;
  report.model = m.model->kind();
  report.encoding = m.encoding->name();
  report.context = c.context;
  report.epochs = c.epochs;
  report.epochs_run = loop.epochs_run;
  report.seed = c.seed;
  report.parameters = m.model->parameter_count();
  report.synergy = synergy.report();
  report.history = history.history();
  result.metrics = report.to_json(m.layout);

  // Step 8: the finished model file.
  m.training = training_record(c, options, result.metrics, train, test);
  writer.write_final();
  result.model = std::move(m);
  return result;
}

}  // namespace

TrainResult train_model(const TrainConfig& c, const std::vector<Recording>& train,
                        const std::vector<Recording>& test, const TrainOptions& options) {
  try {
    return run_training(c, train, test, options);
  } catch (const std::bad_alloc&) {
    double rows = 0;
    for (const auto& r : train) rows += double(r.rows());
    for (const auto& r : test) rows += double(r.rows());
    char mb[32];
    std::snprintf(mb, sizeof mb, "%.0f", rows * kGloveInputs * c.context * sizeof(double) / 1e6);
    throw ConfigError("train: not enough memory for " + std::to_string(static_cast<long long>(rows)) +
                      " rows at data.context " + std::to_string(c.context) + " (the windowed inputs alone take " +
                      mb + " MB) and the model; use fewer rows, a smaller data.context or a smaller model");
  }
}

Dataset evaluation_rows(const TrainedModel& model, const std::vector<Recording>& recordings, double zscore_threshold,
                        std::size_t& dropped) {
  for (const auto& r : recordings) {
    if (!(r.layout == model.layout)) {
      throw ConfigError("eval: " + r.source + " has fingers " + r.layout.letters() +
                        " but the model was trained on " + model.layout.letters());
    }
  }
  // Every row is an evaluation row; the filter, when asked for, judges each recording by its own
  // statistics, as the published code filtered its files.
  RowPlan plan;
  plan.context = model.context();
  plan.filter = {.enabled = zscore_threshold > 0, .threshold = zscore_threshold,
                 .statistics = FilterStatistics::kPerRecording};
  PreparedRows rows = prepare_rows(recordings, {}, plan);
  // No rows would give figures of 0 (a perfect score for nothing): refused, saying what removed them.
  if (rows.windows == 0) throw ConfigError("eval: the recordings hold no rows to evaluate");
  if (rows.test.size() == 0) {
    throw ConfigError("eval: the outlier filter (--filter " + format_number(zscore_threshold) + ") dropped all " +
                      std::to_string(rows.windows) + " rows; nothing is left to evaluate (a larger Z keeps more, 0 "
                      "turns the filter off)");
  }
  dropped = static_cast<std::size_t>(rows.dropped_test);
  return std::move(rows.test);
}

RowVector published_mse_weights(const TrainedModel& model) {
  return TrainingLoss(TrainConfig{}, *model.encoding, model.scaler).mse_weights();
}

ModelFigures figures_from_angles(const TrainedModel& m, const Eigen::MatrixXd& pred_angles, const Dataset& d,
                                 const RowVector& w) {
  return figures_of_predictions(m, m.angles_to_scaled(pred_angles), pred_angles, d.angles, segments_of(d), w);
}

EvalReport evaluation_report(const TrainedModel& model, const std::vector<Recording>& recordings,
                             double zscore_threshold) {
  EvalReport r;
  const Dataset d = evaluation_rows(model, recordings, zscore_threshold, r.dropped_outliers);
  // test_wmse with the published weights, whatever the model was trained with.
  r.figures = figures_of(model, d.inputs, d.angles, segments_of(d), published_mse_weights(model));
  return r;
}

nlohmann::json evaluate_model(const TrainedModel& model, const std::vector<Recording>& recordings,
                              double zscore_threshold) {
  return evaluation_report(model, recordings, zscore_threshold).to_json(model.layout);
}

nlohmann::json EvalReport::to_json(const HandLayout& layout) const {
  nlohmann::json j = figures.to_json(layout);
  j["dropped_outliers"] = dropped_outliers;
  if (ensemble_members > 0) j["ensemble_members"] = ensemble_members;
  return j;
}

nlohmann::json ModelFigures::to_json(const HandLayout& layout) const {
  nlohmann::json j = angle_metrics_json(angles, layout);
  add_pose_metrics_json(poses, layout, j);
  j["test_mse"] = test_mse;
  j["test_wmse"] = test_wmse;
  return j;
}

nlohmann::json TrainReport::to_json(const HandLayout& layout) const {
  nlohmann::json j = test.to_json(layout);
  j["baseline"] = angle_metrics_json(baseline, layout);
  add_pose_metrics_json(baseline_poses, layout, j["baseline"]);
  j["baseline"]["type"] = "weart-sdk-blend";
  j["train_rows"] = train_rows;
  j["validation_rows"] = validation_rows;
  j["dropped_outliers_train"] = dropped_outliers_train;
  j["dropped_outliers_test"] = dropped_outliers_test;
  j["s_per_epoch"] = s_per_epoch;
  j["best_epoch"] = best_epoch;
  j["best_selection_loss"] = best_selection_loss;
  j["selection"] = enum_name(selection, kSelectionNames);
  j["split"] = enum_name(split, kSplitModeNames);
  j["model"] = model;
  j["encoding"] = encoding;
  j["context"] = context;
  j["epochs"] = epochs;
  j["epochs_run"] = epochs_run;
  j["seed"] = seed;
  j["parameters"] = parameters;
  j["synergy"] = synergy.to_json();
  j["history"] = loss_curve_json(history);
  return j;
}

nlohmann::json loss_curve_json(const std::vector<EpochRecord>& history) {
  nlohmann::json curve = nlohmann::json::array();
  for (const auto& h : history) {
    curve.push_back({{"epoch", h.epoch}, {"lr", h.lr}, {"train_loss", h.train_loss}, {"val_loss", h.val_loss}});
  }
  return curve;
}

}  // namespace handretarget
