// Fine-tuning: a trained model adapted to new recordings (a new session, a new user) without
// refitting anything the model maps data with (docs/adaptation.md).
//
// The new recordings go through the base model's own preprocessing: its encoding state, scaler
// and synergy transforms are kept as they are, so the new data is mapped exactly as the base
// model maps it; only network weights change. Validation is time blocks spread over every new
// recording (or its time-ordered tail): adjacent 20 Hz rows are near-copies, so randomly drawn
// validation rows would sit between training rows and flatter the model. Rehearsal rows (the
// base model's own outputs for glove inputs spread over their range, and base recordings when
// given) go into every batch; the epoch with the lowest validation loss is kept; then the guard
// returns a blend of base and tuned weights only if it is clearly better on validation than the
// base, and the base itself otherwise (train/finetune_safety.h). The model header records the
// lineage: the base file's SHA-256, each new file's SHA-256, the settings and the figures.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "handretarget/data/csv.h"
#include "handretarget/io/trained_model.h"
#include "handretarget/train/trainer.h"

namespace handretarget {

enum class Freeze {
  kNone,       // every weight trains
  kHeadsOnly,  // only the modules the architecture registers as heads (ModuleRole::kHead): the
               // FCNN's output layer, the Transformer's per-finger heads and synergy layer
};
inline constexpr EnumName<Freeze> kFreezeNames[] = {{Freeze::kNone, "none"}, {Freeze::kHeadsOnly, "heads-only"}};

// Which rows of the new recordings validate (select the epoch, and judge the guard).
enum class FinetuneValidation {
  kBlocks,  // time blocks spread over each recording (data/split.h SplitMode::kBlocks)
  kTail,    // the last part of each recording in time order (SplitMode::kTime)
};
inline constexpr EnumName<FinetuneValidation> kFinetuneValidationNames[] = {{FinetuneValidation::kBlocks, "blocks"},
                                                                            {FinetuneValidation::kTail, "tail"}};

struct FinetuneOptions {
  int epochs = 30;
  double lr = 3e-4;                   // a third of the training default: the start is already good
  Freeze freeze = Freeze::kNone;
  double validation_fraction = 0.2;   // of each new recording's rows
  FinetuneValidation validation = FinetuneValidation::kBlocks;
  long validation_block_rows = 40;    // kBlocks: 2 s at 20 Hz
  // Rehearsal (train/finetune_safety.h): every batch of b new rows gets ceil(b * rehearsal) rows
  // from a pool of distill_rows glove inputs spread over [0, 1] labelled with the base model's own
  // outputs, plus the rows of base_data (recordings the base was trained on, with their own
  // targets) when given. 0: no rehearsal.
  double rehearsal = 1.0;
  long distill_rows = 8192;
  std::vector<Recording> base_data;
  std::vector<std::string> base_data_paths;  // recorded with their SHA-256 in the lineage
  double l2sp = 0.0;                  // L2-SP strength toward the base weights; 0: none
  // Keep the BatchNorm running statistics at the base's (restored after every step): the first
  // minutes of a session cover few poses, and statistics drawn from them misnormalise the rest.
  bool keep_norm_statistics = false;
  // The guard: the tuned weights, or a blend base + w (tuned - base) for w in blend_weights, are
  // kept only if their validation loss is below (1 - min_gain) times the base's; otherwise the
  // base model comes back bit for bit. The default, half of the way from the base to the tuned
  // weights, is what the protocol of docs/adaptation.md found never worse than the base.
  double min_gain = 0.05;
  std::vector<double> blend_weights = {0.5};
  std::uint64_t seed = 0;             // batch order
  // The finished model is written here at the end, the best epoch so far to out_path + ".partial"
  // until then (io/model_checkpoint.h); empty: nothing is written.
  std::string out_path;
  std::string base_path;              // recorded with its SHA-256 as the lineage
  // The base model file's SHA-256 and size, of the bytes it was loaded from (a pipe cannot be
  // read again); empty: base_path is read for them.
  std::string base_sha256;
  std::uint64_t base_bytes = 0;
  std::vector<std::string> data_paths;
  ProgressFn progress;
};

struct FinetuneReport {
  long train_rows = 0;
  long validation_rows = 0;
  long dropped_outliers = 0;
  std::size_t trained_parameters = 0;
  int epochs_run = 0;
  int best_epoch = 0;               // 0: no epoch beat the base model, which is returned unchanged
  double blend_weight = 1.0;        // the guard's choice: 0 the base, 1 the best epoch's weights
  long rehearsal_pool_rows = 0;
  double base_validation_loss = 0.0;
  double best_validation_loss = 0.0;
  AngleMetrics base_validation;     // the base model on the validation rows
  AngleMetrics validation;          // the returned model on them
  double seconds = 0.0;             // wall time of the whole fine-tuning
  std::vector<EpochRecord> history;

  nlohmann::json to_json(const HandLayout& layout) const;
};

struct FinetuneResult {
  TrainedModel model;
  FinetuneReport report;
};

// base: a finished model (taken over and changed); data: new recordings with the base's layout.
// ConfigError for another layout, a synergy mode whose outputs are not the scaler's columns
// (pca-output), too few rows for one batch or no validation row, or options out of range;
// TrainingError when a loss goes non-finite.
FinetuneResult finetune_model(TrainedModel base, const std::vector<Recording>& data, const FinetuneOptions& options);

}  // namespace handretarget
