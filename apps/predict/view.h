// handretarget-predict view: writes the 3D viewer page for a model and a recording (docs/viewer.md).
#pragma once

#include <functional>
#include <span>
#include <string>

#include <Eigen/Core>

#include "common/cli.h"
#include "handretarget/serve/predictor.h"
#include "handretarget/serve/protocol.h"

namespace handretarget::app {

struct ViewArgs {
  std::string model, data, out;
  bool serve = false;
  int port = 0;
  double request_timeout_s = 10.0;  // --serve: a request's headers must arrive within this
  bool allow_incomplete = false;
  std::string argv0;  // to find the page's assets beside the executable
};

void define_view(CLI::App& cmd, ViewArgs& a);
// load: the predictor from the model file's bytes (read once, after the paths have been checked).
int run_view(const ViewArgs& a, const std::function<Predictor(const std::string& model_bytes)>& load);

// The rows of `inputs` ([N, 4], one time-ordered stream) predicted as `csv` and the server do:
// the server's input policy applied in place first (its counts in sanitizer), then one stream,
// through `filters` (smoothing on times_s, or the logger's 20 Hz when empty; mirroring) if set.
Eigen::MatrixXd predict_glove_stream(const Predictor& predictor, Eigen::MatrixXd& inputs, InputSanitizer& sanitizer,
                                     const PoseFilterOptions& filters = {}, std::span<const double> times_s = {});

}  // namespace handretarget::app
