// Accuracy figures reported by train, eval and the experiment suite.
//
// Angles are compared circularly: d = wrap(pred - true) into (-180, 180], |d| in degrees.
// The Euler MAE is per logged angle column (Joint1Tx, ...), as the published code reports it. The geodesic figures compare each joint's rotation
// R = Ry(y) Rx(x) Rz(z) built from its Euler triple (columns 3j, 3j+1, 3j+2; data/rotation.h):
// the angle of R_pred^T R_true in degrees, [0, 180], blind to which of Unity's two triples was
// logged or predicted. docs/rotations.md defines every figure.
#pragma once

#include <string>
#include <limits>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "handretarget/data/hand_layout.h"

namespace handretarget {

// |wrap(a - b)| in degrees, in [0, 180].
double circular_abs_diff_deg(double a, double b);

// A figure the rows given cannot measure (written as null in JSON).
inline constexpr double kNotMeasured = std::numeric_limits<double>::quiet_NaN();

struct AngleMetrics {
  long rows = 0;
  std::vector<double> mae_deg_per_angle;  // layout angle order
  double mae_deg = 0.0;                   // mean over angles of the per-angle MAE
  double mae_deg_worst = 0.0;
  // Mean absolute frame-to-frame change of the predicted and the recorded angles (degrees),
  // over consecutive rows of the same recording; NaN (JSON null) when no consecutive rows were
  // given, e.g. a random split's test rows.
  double smoothness_pred_deg = kNotMeasured;
  double smoothness_true_deg = kNotMeasured;

  // Geodesic error per joint (3 angle columns): mean over rows, per joint in layout order.
  std::vector<double> geod_deg_per_joint;
  double geod_deg = 0.0;        // mean over joints of geod_deg_per_joint
  double geod_deg_worst = 0.0;  // max of geod_deg_per_joint
  int geod_worst_joint = -1;    // its joint index (-1 when there are no joints)
  // 95th percentile over all rows x joints, linear interpolation between order statistics
  // (numpy.percentile's default): sorted v[0..n-1], position 0.95 (n - 1).
  double geod_deg_p95 = 0.0;
  // Mean frame-to-frame geodesic change of each joint's predicted and recorded rotation
  // (degrees), over consecutive rows of one segment and all joints; NaN without them. Unlike
  // the Euler figure it does not count a jump to Unity's twin triple as motion.
  double geod_smoothness_pred_deg = kNotMeasured;
  double geod_smoothness_true_deg = kNotMeasured;
};

// pred, truth: [N, n_angles] degrees, n_angles a multiple of 3 for the geodesic figures (else
// they stay empty/0). segment[i] identifies the recording of row i, and rows of
// one recording are consecutive frames (pass an empty vector when rows are not time-ordered).
// ConfigError for N = 0: no figure is reported over no rows.
AngleMetrics angle_metrics(const Eigen::MatrixXd& pred, const Eigen::MatrixXd& truth,
                           const std::vector<int>& segment = {});

// {"rows", "mae_deg", "mae_deg_worst", "mae_deg_per_angle": [{"angle": "Joint1Tx", "mae_deg"}],
//  "mae_deg_per_joint" (the same list under its old, misleading name, with "joint" for "angle";
//  written for one more version, docs/metrics.md),
//  "smoothness_pred_deg", "smoothness_true_deg", "geod_deg", "geod_deg_p95", "geod_deg_worst",
//  "geod_deg_worst_joint": "Joint2I", "geod_deg_per_joint": [{"joint": "Joint1T", "name":
//  "Thumb01", "geod_deg"}], "geod_smoothness_pred_deg", "geod_smoothness_true_deg"}.
// ShapeError if m has a different joint count than layout.
nlohmann::json angle_metrics_json(const AngleMetrics& m, const HandLayout& layout);

}  // namespace handretarget
