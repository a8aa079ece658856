#include "handretarget/train/finetune.h"

#include <algorithm>
#include <chrono>
#include <functional>
#include <optional>

#include "handretarget/core/errors.h"
#include "handretarget/core/json_reader.h"
#include "handretarget/core/parallel.h"
#include "handretarget/data/dataset.h"
#include "handretarget/data/pipeline.h"
#include "handretarget/io/atomic_file.h"
#include "handretarget/io/model_checkpoint.h"
#include "handretarget/io/sha256.h"
#include "handretarget/train/epoch_loop.h"
#include "handretarget/train/finetune_safety.h"
#include "handretarget/train/losses.h"
#include "handretarget/train/metrics.h"

namespace handretarget {

namespace {

using Clock = std::chrono::steady_clock;

// The base run's settings (loss, weight decay, batch size, plateau, early stop), or the defaults
// for a model file without a readable config.
TrainConfig base_config(const TrainedModel& m) {
  if (m.training.is_object() && m.training.contains("config") && m.training["config"].is_object()) {
    try {
      return TrainConfig::from_json(m.training["config"], "the base model's training config");
    } catch (const ConfigError&) {
      // A config this build no longer reads: the loss settings below fall back to the defaults.
    }
  }
  return TrainConfig{};
}

// The validation split of the new recordings' rows (FinetuneOptions::validation).
SplitOptions validation_split(const FinetuneOptions& o) {
  if (o.validation == FinetuneValidation::kTail) {
    return {.mode = SplitMode::kTime, .test_fraction = o.validation_fraction, .val_fraction = 0.0};
  }
  return {.mode = SplitMode::kBlocks, .test_fraction = o.validation_fraction, .val_fraction = 0.0,
          .block_rows = o.validation_block_rows};
}

std::string validation_text(const FinetuneOptions& o) {
  if (o.validation == FinetuneValidation::kTail) {
    return "the last " + format_number(o.validation_fraction) + " of each new recording, in time order";
  }
  return "time blocks of " + std::to_string(o.validation_block_rows) + " rows, one in every " +
         format_number(1.0 / o.validation_fraction) + " of each new recording";
}

void check_safety_options(const FinetuneOptions& o) {
  if (!(o.rehearsal >= 0.0 && o.rehearsal <= 100.0)) throw ConfigError("finetune: --rehearsal must be in [0, 100]");
  if (!(o.distill_rows >= 0 && o.distill_rows <= 10000000)) {
    throw ConfigError("finetune: --distill-rows must be in 0..10000000");
  }
  if (!(o.l2sp >= 0.0 && o.l2sp <= 1e6)) throw ConfigError("finetune: --l2sp must be in [0, 1e6]");
  if (!(o.min_gain >= 0.0 && o.min_gain < 1.0)) throw ConfigError("finetune: --min-gain must be in [0, 1)");
  if (o.validation == FinetuneValidation::kBlocks && o.validation_block_rows < 1) {
    throw ConfigError("finetune: --validation-block must be at least 1 row");
  }
  if (o.blend_weights.empty()) throw ConfigError("finetune: --blend needs at least one weight");
  for (double w : o.blend_weights) {
    if (!(w > 0.0 && w <= 1.0)) throw ConfigError("finetune: every --blend weight must be in (0, 1]");
  }
  if (o.rehearsal > 0.0 && o.distill_rows == 0 && o.base_data.empty()) {
    throw ConfigError("finetune: --rehearsal needs rehearsal rows: --distill-rows above 0 or --base-data");
  }
}

// The rehearsal pool: glove inputs spread over the input range with the base model's own
// outputs as targets, then the base recordings' rows with their recorded targets.
std::pair<Matrix, Matrix> rehearsal_pool(const TrainedModel& m, const FinetuneOptions& o, Index input_cols) {
  const int context = m.context();
  Eigen::MatrixXd x(0, input_cols);
  Eigen::MatrixXd y;
  if (o.distill_rows > 0) {
    x = spread_glove_inputs(o.distill_rows, static_cast<int>(input_cols / context), context, o.seed ^ 0xd1571ULL);
    y = m.outputs_to_scaled(m.predict_outputs(x));
  }
  if (!o.base_data.empty()) {
    for (const auto& r : o.base_data) {
      if (!(r.layout == m.layout)) {
        throw ConfigError("finetune: --base-data " + r.source + " has fingers " + r.layout.letters() +
                          " but the base model has " + m.layout.letters());
      }
    }
    RowPlan plan;
    plan.context = context;
    const Dataset d = prepare_rows(o.base_data, {}, plan).test;
    const Eigen::MatrixXd yb = m.angles_to_scaled(d.angles);
    Eigen::MatrixXd xs(x.rows() + d.size(), input_cols), ys(x.rows() + d.size(), yb.cols());
    if (x.rows() > 0) {
      xs.topRows(x.rows()) = x;
      ys.topRows(x.rows()) = y;
    }
    xs.bottomRows(d.size()) = d.inputs;
    ys.bottomRows(d.size()) = yb;
    x = std::move(xs);
    y = std::move(ys);
  }
  return {x.cast<float>(), y.cast<float>()};
}

nlohmann::json metrics_brief(const AngleMetrics& a) {
  return {{"rows", a.rows}, {"mae_deg", a.mae_deg}, {"geod_deg", a.geod_deg}, {"geod_deg_p95", a.geod_deg_p95}};
}

}  // namespace

FinetuneResult finetune_model(TrainedModel m, const std::vector<Recording>& data, const FinetuneOptions& o) {
  const auto t0 = Clock::now();
  if (!m.model || !m.encoding) throw ConfigError("finetune: the base model has no network or encoding");
  if (data.empty()) throw ConfigError("finetune: no new recordings given (--data)");
  if (!(o.epochs >= 1 && o.epochs <= 1000000)) throw ConfigError("finetune: --epochs must be in 1..1000000");
  if (!(o.lr > 0.0 && o.lr <= 1.0)) throw ConfigError("finetune: --lr must be in (0, 1]");
  if (!(o.validation_fraction > 0.0 && o.validation_fraction < 1.0)) {
    throw ConfigError("finetune: --validation must be in (0, 1) (the tail fraction of each recording)");
  }
  for (const auto& r : data) {
    if (!(r.layout == m.layout)) {
      throw ConfigError("finetune: " + r.source + " has fingers " + r.layout.letters() + " but the base model has " +
                        m.layout.letters());
    }
  }
  if (m.outputs_are_components()) {
    throw ConfigError("finetune: the base model is in synergy mode pca-output (it predicts PCA components); "
                      "fine-tuning supports models that predict the scaler's columns (synergy none, pca-loss, "
                      "ae-latent)");
  }
  check_safety_options(o);
  TrainConfig c = base_config(m);
  c.adam.lr = static_cast<float>(o.lr);

  // The base model's mapping, unchanged: windows of its context, targets through its encoding
  // and scaler. Only the outlier filter's statistics come from the new training rows, as a
  // training run takes them from its own.
  // Validation is the split's test part (data/split.h): time blocks spread over each recording,
  // or its last validation_fraction.
  RowPlan plan;
  plan.context = m.context();
  plan.split = validation_split(o);
  const double threshold = m.preprocessing.value("zscore_threshold", 0.0);
  plan.filter = {.enabled = m.preprocessing.value("filter", false) && threshold > 0.0, .threshold = threshold,
                 .statistics = FilterStatistics::kTrainingRows, .test_rows = true};
  PreparedRows rows = prepare_rows(data, {}, plan);
  FinetuneReport report;
  report.dropped_outliers = rows.dropped_train + rows.dropped_test;
  if (rows.train.size() < std::max(2, c.batch_size) || rows.test.size() == 0) {
    throw ConfigError("finetune: the new data gives " + std::to_string(rows.train.size()) + " training and " +
                      std::to_string(rows.test.size()) + " validation rows (of " + std::to_string(rows.windows) +
                      " rows, " + validation_text(o) + " for validation; the base model's outlier filter dropped " +
                      std::to_string(report.dropped_outliers) + "); it needs at least " +
                      std::to_string(std::max(2, c.batch_size)) + " and 1: give more rows or change --validation");
  }
  const Dataset train = std::move(rows.train);
  const Dataset val = std::move(rows.test);
  report.train_rows = train.size();
  report.validation_rows = val.size();

  // heads-only: the modules the architecture registered as heads (nn/module.h ModuleRole).
  std::vector<Tensor> params;
  const auto trained = o.freeze == Freeze::kNone ? m.model->named_parameters() : m.model->named_head_parameters();
  for (const auto& [name, t] : trained) params.push_back(t);
  if (params.empty()) throw ConfigError("finetune: --freeze heads-only found no head modules in " + m.model->kind());
  for (const auto& t : params) report.trained_parameters += static_cast<std::size_t>(t.value().size());

  const TrainingLoss loss_fn(c, *m.encoding, m.scaler);
  const Matrix x_train = train.inputs.cast<float>();
  const Matrix y_train = m.angles_to_scaled(train.angles).cast<float>();
  const Matrix x_val = val.inputs.cast<float>();
  const Matrix y_val = m.angles_to_scaled(val.angles).cast<float>();
  const auto val_loss = [&] {
    return loss_fn.evaluate(m.outputs_to_scaled(m.predict_outputs(val.inputs)).cast<float>(), y_val);
  };
  const std::vector<int> val_segments = segments_of(val);
  m.model->eval();
  report.base_validation_loss = val_loss();
  report.base_validation = angle_metrics(m.predict_angles(val.inputs), val.angles, val_segments);
  // The base weights, to return if no epoch beats them.
  auto state = m.model->named_state();
  std::vector<Matrix> base_state;
  for (auto& [name, value] : state) base_state.push_back(*value);

  // The lineage, written into every checkpoint and the finished file.
  // The base model's record from the bytes it was loaded from where the caller has them: a pipe
  // read again would give nothing (and block until a writer came).
  nlohmann::json base_record = nullptr;
  if (!o.base_path.empty()) {
    base_record = o.base_sha256.empty()
                      ? file_records({o.base_path}).at(0)
                      : nlohmann::json{{"path", o.base_path}, {"sha256", o.base_sha256}, {"bytes", o.base_bytes}};
  }
  nlohmann::json lineage = {
      {"base_model", base_record},
      {"data_files", file_records(o.data_paths, data)},
      {"freeze", enum_name(o.freeze, kFreezeNames)},
      {"epochs", o.epochs},
      {"lr", o.lr},
      {"seed", o.seed},
      {"validation", validation_text(o)},
      {"rehearsal", o.rehearsal},
      {"distill_rows", o.rehearsal > 0.0 ? o.distill_rows : 0},
      {"base_data_files", o.base_data.empty() ? nlohmann::json::array() : file_records(o.base_data_paths, o.base_data)},
      {"l2sp", o.l2sp},
      {"keep_norm_statistics", o.keep_norm_statistics},
      {"min_gain", o.min_gain},
      {"blend_weights", o.blend_weights},
      {"train_rows", report.train_rows},
      {"validation_rows", report.validation_rows}};
  const nlohmann::json base_training = m.training;

  struct Checkpoint : EpochObserver {
    const FinetuneOptions& o;
    TrainedModel& m;
    const nlohmann::json& lineage;
    Checkpoint(const FinetuneOptions& opts, TrainedModel& model, const nlohmann::json& l) : o(opts), m(model), lineage(l) {}
    void on_epoch_end(const EpochRecord& r, int) override {
      if (o.out_path.empty() || !r.improved) return;
      m.training = {{"finetune", lineage}, {"best_epoch", r.epoch}, {"best_selection_loss", r.val_loss},
                    {"complete", false}};
      save_partial_model(o.out_path, m);
    }
  } checkpoint(o, m, lineage);

  std::optional<RehearsalMix> rehearsal;
  if (o.rehearsal > 0.0) {
    auto [px, py] = rehearsal_pool(m, o, x_train.cols());
    report.rehearsal_pool_rows = px.rows();
    rehearsal.emplace(std::move(px), std::move(py), o.rehearsal, o.seed ^ 0x7e4ea75a1ULL);
  }
  const L2SpPenalty l2sp(params, o.l2sp);
  const FrozenStatistics frozen_statistics(*m.model);

  Adam adam(params, c.adam);
  PlateauObserver plateau(adam, c.plateau);
  EarlyStopObserver early_stop(c.early_stop_patience);
  HistoryObserver history;
  ProgressObserver progress(o.progress);
  EpochLoopResult loop;
  {
    ScopedThreads threads(c.threads);
    loop = run_epoch_loop(
        *m.model, adam, x_train, y_train,
        [&](const Tensor& x, const Tensor& y) { return loss_fn(m.model->forward(x), y); },
        [&](double) { return val_loss(); },
        // The training loss is a mean over rows (train/losses.h), so steps may run data-parallel.
        {.epochs = o.epochs, .batch_size = c.batch_size, .min_batch = 2, .shuffle_seed = o.seed ^ 0x5deece66dULL,
         .after_step = o.keep_norm_statistics ? std::function<void()>([&] { frozen_statistics.restore(); }) : nullptr,
         .extend_batch = rehearsal ? std::function<void(Matrix&, Matrix&)>(
                                         [&](Matrix& x, Matrix& y) { rehearsal->extend(x, y); })
                                   : nullptr,
         .before_step = o.l2sp > 0.0 ? std::function<void()>([&] { l2sp.add_gradient(); }) : nullptr,
         .row_mean_loss = true},
        {&checkpoint, &plateau, &early_stop, &history, &progress});
  }
  report.epochs_run = loop.epochs_run;
  report.history = history.history();
  // The guard: the best epoch's weights (the loop restored them), or a blend of them with the
  // base, only if clearly better on validation than the base; else the base bit for bit.
  m.model->eval();
  {
    std::vector<Matrix*> slots;
    std::vector<Matrix> tuned_state;
    for (auto& [name, value] : state) {
      slots.push_back(value);
      tuned_state.push_back(*value);
    }
    const GuardChoice g = guard_blend(slots, base_state, tuned_state, o.blend_weights, o.min_gain,
                                      report.base_validation_loss, val_loss);
    report.blend_weight = g.weight;
    report.best_epoch = g.weight > 0.0 ? loop.best_epoch : 0;
    report.best_validation_loss = g.loss;
  }
  m.model->eval();
  report.validation = angle_metrics(m.predict_angles(val.inputs), val.angles, val_segments);
  report.seconds = std::chrono::duration<double>(Clock::now() - t0).count();

  lineage["best_epoch"] = report.best_epoch;
  lineage["blend_weight"] = report.blend_weight;
  lineage["epochs_run"] = report.epochs_run;
  lineage["figures"] = {{"base_validation", metrics_brief(report.base_validation)},
                        {"validation", metrics_brief(report.validation)},
                        {"base_validation_loss", report.base_validation_loss},
                        {"best_validation_loss", report.best_validation_loss},
                        {"seconds", report.seconds}};
  m.training = {{"finetune", lineage}, {"base_training", base_training}, {"best_epoch", report.best_epoch},
                {"complete", true}};
  if (!o.out_path.empty()) save_finished_model(o.out_path, m);
  return {std::move(m), std::move(report)};
}

nlohmann::json FinetuneReport::to_json(const HandLayout& layout) const {
  return {{"train_rows", train_rows},
          {"validation_rows", validation_rows},
          {"dropped_outliers", dropped_outliers},
          {"trained_parameters", trained_parameters},
          {"epochs_run", epochs_run},
          {"best_epoch", best_epoch},
          {"blend_weight", blend_weight},
          {"rehearsal_pool_rows", rehearsal_pool_rows},
          {"base_validation_loss", base_validation_loss},
          {"best_validation_loss", best_validation_loss},
          {"base_validation", angle_metrics_json(base_validation, layout)},
          {"validation", angle_metrics_json(validation, layout)},
          {"seconds", seconds},
          {"history", loss_curve_json(history)}};
}

}  // namespace handretarget
