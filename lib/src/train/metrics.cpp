#include "handretarget/train/metrics.h"

#include <algorithm>
#include <cmath>

#include "handretarget/core/errors.h"
#include "handretarget/core/shape.h"

namespace handretarget {

double circular_abs_diff_deg(double a, double b) {
  double d = std::fmod(a - b, 360.0);
  if (d < 0) d += 360.0;
  return d > 180.0 ? 360.0 - d : d;
}

AngleMetrics angle_metrics(const Eigen::MatrixXd& pred, const Eigen::MatrixXd& truth,
                           const std::vector<int>& segment) {
  if (pred.rows() != truth.rows() || pred.cols() != truth.cols()) {
    throw_shape_error("angle_metrics", "pred", {pred.rows(), pred.cols()}, "truth",
                      {truth.rows(), truth.cols()}, "shapes must match");
  }
  AngleMetrics m;
  m.rows = pred.rows();
  const Index n = pred.rows(), a = pred.cols();
  m.mae_deg_per_angle.assign(static_cast<std::size_t>(a), 0.0);
  for (Index j = 0; j < a; ++j) {
    double s = 0.0;
    for (Index i = 0; i < n; ++i) s += circular_abs_diff_deg(pred(i, j), truth(i, j));
    m.mae_deg_per_angle[static_cast<std::size_t>(j)] = n > 0 ? s / static_cast<double>(n) : 0.0;
  }
  if (a > 0) {
    double s = 0.0;
    for (double v : m.mae_deg_per_angle) s += v;
    m.mae_deg = s / static_cast<double>(a);
    m.mae_deg_worst = *std::max_element(m.mae_deg_per_angle.begin(), m.mae_deg_per_angle.end());
  }
  if (!segment.empty()) {
    if (static_cast<Index>(segment.size()) != n) {
      throw ShapeError("angle_metrics: segment has " + std::to_string(segment.size()) +
                       " entries for " + std::to_string(n) + " rows");
    }
    double sp = 0.0, st = 0.0;
    long count = 0;
    for (Index i = 1; i < n; ++i) {
      if (segment[static_cast<std::size_t>(i)] != segment[static_cast<std::size_t>(i - 1)]) continue;
      for (Index j = 0; j < a; ++j) {
        sp += circular_abs_diff_deg(pred(i, j), pred(i - 1, j));
        st += circular_abs_diff_deg(truth(i, j), truth(i - 1, j));
      }
      count += a;
    }
    if (count > 0) {
      m.smoothness_pred_deg = sp / static_cast<double>(count);
      m.smoothness_true_deg = st / static_cast<double>(count);
    }
  }
  return m;
}

nlohmann::json angle_metrics_json(const AngleMetrics& m, const HandLayout& layout) {
  nlohmann::json per = nlohmann::json::array();
  for (std::size_t j = 0; j < m.mae_deg_per_angle.size(); ++j) {
    per.push_back({{"joint", layout.angle_column(static_cast<int>(j))},
                   {"mae_deg", m.mae_deg_per_angle[j]}});
  }
  return {{"rows", m.rows},
          {"mae_deg", m.mae_deg},
          {"mae_deg_worst", m.mae_deg_worst},
          {"mae_deg_per_joint", per},
          {"smoothness_pred_deg", m.smoothness_pred_deg},
          {"smoothness_true_deg", m.smoothness_true_deg}};
}

}  // namespace handretarget
