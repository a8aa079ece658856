// The training run behind `handretarget-train`, a pipeline of named steps (trainer.cpp):
//   1-2 prepare_data      the config's RowPlan through the data layer's row pipeline
//                         (data/pipeline.h): windows, the z-score filter, the split
//   3   fit_preprocessing the encoding and the scaler, fitted on the training part
//   4   synergy           PCA fitted or autoencoder trained on the training targets; it also
//                         supplies the training loss (train/synergy_training.h)
//   5   build_model       make_model with the output count the synergy mode implies
//   6   run_epoch_loop    Adam, with observers: model file writer, ReduceLROnPlateau, early stop,
//                         loss history, progress line (train/epoch_loop.h); best epoch kept
//   7   evaluate_test     test figures beside the Weart SDK blend baseline
//   8   write             the finished model file
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "handretarget/data/csv.h"
#include "handretarget/data/dataset.h"
#include "handretarget/io/trained_model.h"
#include "handretarget/train/config.h"
#include "handretarget/train/epoch_loop.h"
#include "handretarget/train/metrics.h"
#include "handretarget/train/pose_metrics.h"
#include "handretarget/train/synergy_training.h"

namespace handretarget {

using ProgressFn = std::function<void(const EpochRecord&, int total_epochs)>;

struct TrainOptions {
  // The finished model is written here at the end; until then the best epoch so far goes to
  // out_path + ".partial" (io/model_checkpoint.h), so an unfinished run never replaces out_path.
  std::string out_path;
  ProgressFn progress;           // called once per epoch (after the other observers)
  std::vector<std::string> train_paths;  // recorded with hashes in the model metadata
  std::vector<std::string> test_paths;
};

// A model's figures on some rows (docs/metrics.md).
struct ModelFigures {
  AngleMetrics angles;     // per-angle MAE, geodesic errors, smoothness
  PoseMetrics poses;       // fingertip and joint positions (mm), plausibility
  double test_mse = 0.0;   // MSE of the scaled encoded targets
  double test_wmse = 0.0;  // the same with the MSE part's column weights (train/losses.h)

  nlohmann::json to_json(const HandLayout& layout) const;
};

// What a training run measured; to_json is the metrics file.
struct TrainReport {
  ModelFigures test;      // the model on the test rows
  AngleMetrics baseline;  // the Weart SDK blend, fitted on the training rows, on the same rows
  PoseMetrics baseline_poses;
  long train_rows = 0;
  long validation_rows = 0;
  long dropped_outliers_train = 0;
  long dropped_outliers_test = 0;
  double s_per_epoch = 0.0;  // training steps only, epochs 2.. (train/epoch_loop.h)
  int best_epoch = 0;
  double best_selection_loss = 0.0;
  Selection selection = Selection::kValidation;
  SplitMode split = SplitMode::kRandom;  // kFiles when test recordings were given
  std::string model;                     // Model::kind()
  std::string encoding;                  // TargetEncoding::name()
  int context = 1;
  int epochs = 0;
  int epochs_run = 0;
  std::uint64_t seed = 0;
  std::size_t parameters = 0;
  SynergyReport synergy;
  std::vector<EpochRecord> history;

  nlohmann::json to_json(const HandLayout& layout) const;
};

struct TrainResult {
  TrainedModel model;      // the best epoch's weights
  TrainReport report;
  nlohmann::json metrics;  // report.to_json: what --metrics writes (docs/metrics.md)
};

// train: recordings to train on; test: a by-file test set, or empty to split train per config.
TrainResult train_model(const TrainConfig& config, const std::vector<Recording>& train,
                        const std::vector<Recording>& test, const TrainOptions& options);

// Per row of d, a segment id shared by consecutive rows of one recording (so frame-to-frame
// figures compare real neighbouring frames).
std::vector<int> segments_of(const Dataset& d);
// The metrics file's loss curve: [{"epoch", "lr", "train_loss", "val_loss"}].
nlohmann::json loss_curve_json(const std::vector<EpochRecord>& history);

// [{"path", "sha256", "bytes"}] of each file: the lineage records of the model header. A path
// that one of loaded was read from (Recording::source) gets the hash of the bytes that were
// parsed, so a pipe is hashed as read, not read again; any other path is read now (sha256 null
// if it cannot be).
nlohmann::json file_records(const std::vector<std::string>& paths, const std::vector<Recording>& loaded = {});

// What an evaluation measured; to_json is what `eval --metrics` writes: ModelFigures::to_json
// plus "dropped_outliers" (and "ensemble_members" for an ensemble).
struct EvalReport {
  ModelFigures figures;
  std::size_t dropped_outliers = 0;
  std::size_t ensemble_members = 0;  // 0: one model (train/ensemble.h gives the count)

  nlohmann::json to_json(const HandLayout& layout) const;
};

// Evaluates a model on every row of recordings (filtered only when zscore_threshold > 0).
EvalReport evaluation_report(const TrainedModel& model, const std::vector<Recording>& recordings,
                             double zscore_threshold = 0.0);
// evaluation_report(...).to_json(model.layout).
nlohmann::json evaluate_model(const TrainedModel& model, const std::vector<Recording>& recordings,
                              double zscore_threshold = 0.0);

// The rows evaluate_model judges (data/pipeline.h, a plan without a split): windows of every
// row at the model's context, filtered per recording only when zscore_threshold > 0 (dropped:
// how many went). ConfigError when a recording's fingers
// differ from the model's.
Dataset evaluation_rows(const TrainedModel& model, const std::vector<Recording>& recordings, double zscore_threshold,
                        std::size_t& dropped);
// The published loss's column weights for test_wmse (train/losses.h).
RowVector published_mse_weights(const TrainedModel& model);
// The figures of predicted angles [d.size(), n_angles] on d, test_mse / test_wmse from the
// angles re-encoded with m's encoding and scaler (an ensemble's, train/ensemble.h).
ModelFigures figures_from_angles(const TrainedModel& m, const Eigen::MatrixXd& pred_angles, const Dataset& d,
                                 const RowVector& w);

}  // namespace handretarget
