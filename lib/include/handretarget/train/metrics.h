// Accuracy figures reported by train, eval and the experiment suite.
//
// Angles are compared circularly: d = wrap(pred - true) into (-180, 180], |d| in degrees.
// "Per joint" for the Euler MAE means per logged angle column (Joint1Tx, ...), as the
// published code reports it.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "handretarget/data/hand_layout.h"

namespace handretarget {

// |wrap(a - b)| in degrees, in [0, 180].
double circular_abs_diff_deg(double a, double b);

struct AngleMetrics {
  long rows = 0;
  std::vector<double> mae_deg_per_angle;  // layout angle order
  double mae_deg = 0.0;                   // mean over angles of the per-angle MAE
  double mae_deg_worst = 0.0;
  // Mean absolute frame-to-frame change of the predicted and the recorded angles (degrees),
  // over consecutive rows of the same recording; 0 when no consecutive rows were given.
  double smoothness_pred_deg = 0.0;
  double smoothness_true_deg = 0.0;
};

// pred, truth: [N, n_angles] degrees. segment[i] identifies the recording of row i, and rows of
// one recording are consecutive frames (pass an empty vector when rows are not time-ordered).
AngleMetrics angle_metrics(const Eigen::MatrixXd& pred, const Eigen::MatrixXd& truth,
                           const std::vector<int>& segment = {});

// {"mae_deg": ..., "mae_deg_worst": ..., "mae_deg_per_joint": [{"joint": "Joint1Tx", "mae_deg": ...}]}
nlohmann::json angle_metrics_json(const AngleMetrics& m, const HandLayout& layout);

}  // namespace handretarget
