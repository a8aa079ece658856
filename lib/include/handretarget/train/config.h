// The training configuration (configs/*.json). Every key is optional; unknown keys and bad
// values are ConfigErrors naming the key. docs/configuration.md lists every key.
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "handretarget/core/file_io.h"
#include "handretarget/core/json_reader.h"
#include "handretarget/data/split.h"
#include "handretarget/train/augment.h"
#include "handretarget/train/optimizer.h"
#include "handretarget/train/synergy_config.h"

namespace handretarget {

// What a config reader reads at most: 1 MiB (the shipped configs are about 1 KiB).
inline constexpr ReadLimit kConfigReadLimit{"a config file", 1ull << 20, 0};

// Which test rows the outlier filter judges (data.filter_test).
enum class FilterTest { kAuto, kAlways, kNever };
// What picks the best epoch and drives the learning-rate schedule (split.selection).
enum class Selection { kValidation, kTest };
// Where the filter's and scaler's statistics come from (split.statistics).
enum class Statistics { kTrain, kAll };
// training.loss (train/losses.h).
enum class LossKind { kWeightedMse, kMse, kGeodesic, kMseGeodesic };
// training.schedule: ReduceLROnPlateau on the selection loss, or cosine with warm-up (train/lr_schedule.h).
enum class Schedule { kPlateau, kCosine };

// The names configs and metrics files use.
inline constexpr EnumName<FilterTest> kFilterTestNames[] = {
    {FilterTest::kAuto, "auto"}, {FilterTest::kAlways, "always"}, {FilterTest::kNever, "never"}};
inline constexpr EnumName<Selection> kSelectionNames[] = {{Selection::kValidation, "validation"},
                                                          {Selection::kTest, "test"}};
inline constexpr EnumName<Statistics> kStatisticsNames[] = {{Statistics::kTrain, "train"}, {Statistics::kAll, "all"}};
inline constexpr EnumName<LossKind> kLossNames[] = {{LossKind::kWeightedMse, "weighted_mse"},
                                                    {LossKind::kMse, "mse"},
                                                    {LossKind::kGeodesic, "geodesic"},
                                                    {LossKind::kMseGeodesic, "mse+geodesic"}};
inline constexpr EnumName<Schedule> kScheduleNames[] = {{Schedule::kPlateau, "plateau"}, {Schedule::kCosine, "cosine"}};
// split.mode: a config names random or time; by file comes from giving test recordings.
inline constexpr EnumName<SplitMode> kConfigSplitNames[] = {{SplitMode::kRandom, "random"},
                                                            {SplitMode::kTime, "time"}};

// training.threads when a config does not set it: the hardware's threads
// (std::thread::hardware_concurrency), at most kDefaultTrainingThreadsCap, at least 1. The cap is
// the most cores measured (a 2-vCPU machine; docs/performance.md has the figures, including that
// two threads lose on a machine whose cores are busy with other work). Training is deterministic
// for a seed and thread count; one and two threads differ by float rounding where a step runs as
// data-parallel shards (docs/architecture.md, Determinism).
inline constexpr int kDefaultTrainingThreadsCap = 2;
int default_training_threads();

struct TrainConfig {
  // "model": architecture options passed to make_model ({"type": "fcnn"} by default).
  nlohmann::json model = {{"type", "fcnn"}};
  // "encoding": target encoding spec passed to make_encoding.
  nlohmann::json encoding = {{"name", "euler-sincos"}};

  // "data"
  int context = 1;                 // glove frames per sample (1 = the published models)
  bool filter = true;              // z-score outlier filter on training rows
  double zscore_threshold = 2.5;
  // Test rows the training statistics call outliers (tracking glitches): "auto" (default) drops
  // them from random and time splits, as the published code did by filtering before splitting,
  // and judges a by-file test set (--test-data) on every row; "always" / "never" force it. The
  // counts are reported. `eval` judges every row unless asked.
  FilterTest filter_test = FilterTest::kAuto;
  double input_tolerance = 1e-3;

  // "split"
  SplitMode split = SplitMode::kRandom;  // random | time (contiguous blocks); --test-data means by file
  double test_fraction = 0.2;
  double validation_fraction = 0.1;  // carved out of the training part
  std::uint64_t split_seed = 42;
  // "validation" (default): best epoch and LR schedule use a validation part of the training
  // data; the test set is only reported. "test": the published code's behaviour (flatters).
  Selection selection = Selection::kValidation;
  // "train" (default): scaler and filter statistics from training rows only. "all": the
  // published code's random-split behaviour (filter each file and fit the scaler before splitting).
  Statistics statistics = Statistics::kTrain;

  // "training"
  int epochs = 300;
  int batch_size = 64;
  AdamOptions adam{1e-3f, 0.9f, 0.999f, 1e-8f, 1e-5f};
  PlateauOptions plateau{10, 0.5f, 0.0f, 1e-4f};
  Schedule schedule = Schedule::kPlateau;
  int warmup_epochs = 0;  // of the cosine schedule: the rate rises linearly over these epochs
  std::uint64_t seed = 0;
  // weighted_mse | mse | geodesic | mse+geodesic (train/losses.h). The geodesic ones need
  // encoding rot6d or quat: any other encoding is a ConfigError naming training.loss.
  LossKind loss = LossKind::kWeightedMse;
  double sin_weight = 2.0;            // weight of each ".sin" column in weighted_mse (published)
  double geodesic_weight = 1.0;       // weight of the geodesic term (radians) in mse+geodesic
  int threads = default_training_threads();
  // Stop once this many epochs in a row have not improved the selection loss (0: never; the
  // published protocol trains every epoch).
  int early_stop_patience = 0;
  // Exponential moving average of the weights (train/weight_average.h): 0 = off; otherwise the
  // decay in (0, 1), and the average is what is selected, checkpointed and written.
  double ema_decay = 0.0;
  // training.augment: noise and per-batch gain/offset of the glove inputs (train/augment.h).
  AugmentOptions augment;

  // "synergy": PCA / autoencoder synergies and the range constraint (train/synergy_config.h).
  SynergyConfig synergy;

  // The published protocol preset: selection "test", statistics "all".
  static TrainConfig from_json(const nlohmann::json& j, const std::string& source);
  static TrainConfig from_file(const std::string& path);
  nlohmann::json to_json() const;
};

}  // namespace handretarget
