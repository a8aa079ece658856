// The training configuration (configs/*.json). Every key is optional; unknown keys and bad
// values are ConfigErrors naming the key. docs/configuration.md lists every key.
#pragma once

#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

#include "handretarget/train/optimizer.h"

namespace handretarget {

struct TrainConfig {
  // "model": architecture options passed to make_model ({"type": "fcnn"} by default).
  nlohmann::json model = {{"type", "fcnn"}};
  // "encoding": target encoding spec passed to make_encoding.
  nlohmann::json encoding = {{"name", "euler-sincos"}};

  // "data"
  int context = 1;                 // glove frames per sample (1 = the published models)
  bool filter = true;              // z-score outlier filter on training rows
  double zscore_threshold = 2.5;
  bool filter_test = false;        // also drop test rows the training statistics call outliers
  double input_tolerance = 1e-3;

  // "split"
  std::string split = "random";    // random | time (contiguous blocks) ; --test-data means by file
  double test_fraction = 0.2;
  double validation_fraction = 0.1;  // carved out of the training part
  std::uint64_t split_seed = 42;
  // "validation" (default): best epoch and LR schedule use a validation part of the training
  // data; the test set is only reported. "test": the published code's behaviour (flatters).
  std::string selection = "validation";
  // "train" (default): scaler and filter statistics from training rows only. "all": the
  // published code's random-split behaviour (filter each file and fit the scaler before splitting).
  std::string statistics = "train";

  // "training"
  int epochs = 300;
  int batch_size = 64;
  AdamOptions adam{1e-3f, 0.9f, 0.999f, 1e-8f, 1e-5f};
  PlateauOptions plateau{10, 0.5f, 0.0f, 1e-4f};
  std::uint64_t seed = 0;
  std::string loss = "weighted_mse";  // weighted_mse | mse
  double sin_weight = 2.0;            // weight of each ".sin" column in weighted_mse (published)
  int threads = 1;

  // The published protocol preset: selection "test", statistics "all".
  static TrainConfig from_json(const nlohmann::json& j, const std::string& source);
  static TrainConfig from_file(const std::string& path);
  nlohmann::json to_json() const;
};

}  // namespace handretarget
