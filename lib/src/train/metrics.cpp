#include "handretarget/train/metrics.h"

#include <algorithm>
#include <cmath>

#include "handretarget/core/errors.h"
#include "handretarget/core/shape.h"
#include "handretarget/data/rotation.h"

namespace handretarget {

namespace {

// v is reordered. numpy.percentile's default ("linear"): position q (n - 1) in sorted order.
double percentile(std::vector<double>& v, double q) {
  if (v.empty()) return 0.0;
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(lo), v.end());
  const double a = v[lo];
  // After nth_element everything past lo is >= v[lo]; the next order statistic is their minimum.
  const double b = hi == lo ? a : *std::min_element(v.begin() + static_cast<std::ptrdiff_t>(lo) + 1, v.end());
  return a + (pos - static_cast<double>(lo)) * (b - a);
}

std::vector<Eigen::Matrix3d> joint_matrices(const Eigen::MatrixXd& angles, int n_joints) {
  std::vector<Eigen::Matrix3d> r(static_cast<std::size_t>(angles.rows() * n_joints));
  for (Index i = 0; i < angles.rows(); ++i) {
    for (int j = 0; j < n_joints; ++j) {
      r[static_cast<std::size_t>(i * n_joints + j)] = unity_euler_to_matrix(joint_triple(angles, i, j));
    }
  }
  return r;
}

void add_geodesic_metrics(const Eigen::MatrixXd& pred, const Eigen::MatrixXd& truth,
                          const std::vector<int>& segment, AngleMetrics& m) {
  const Index n = pred.rows();
  const int k = static_cast<int>(pred.cols() / kAnglesPerJoint);
  if (k == 0 || pred.cols() % kAnglesPerJoint != 0) return;
  const auto rp = joint_matrices(pred, k);
  const auto rt = joint_matrices(truth, k);
  const auto at = [k](Index i, int j) { return static_cast<std::size_t>(i * k + j); };
  std::vector<double> all(static_cast<std::size_t>(n * k));
  m.geod_deg_per_joint.assign(static_cast<std::size_t>(k), 0.0);
  for (Index i = 0; i < n; ++i) {
    for (int j = 0; j < k; ++j) {
      const double g = geodesic_angle_deg(rp[at(i, j)], rt[at(i, j)]);
      all[at(i, j)] = g;
      m.geod_deg_per_joint[static_cast<std::size_t>(j)] += g;
    }
  }
  if (n > 0) {
    for (double& v : m.geod_deg_per_joint) v /= static_cast<double>(n);
  }
  double s = 0.0;
  for (int j = 0; j < k; ++j) {
    const double v = m.geod_deg_per_joint[static_cast<std::size_t>(j)];
    s += v;
    if (m.geod_worst_joint < 0 || v > m.geod_deg_worst) {
      m.geod_deg_worst = v;
      m.geod_worst_joint = j;
    }
  }
  m.geod_deg = s / static_cast<double>(k);
  m.geod_deg_p95 = percentile(all, 0.95);
  if (segment.empty()) return;
  double sp = 0.0, st = 0.0;
  long count = 0;
  for (Index i = 1; i < n; ++i) {
    if (segment[static_cast<std::size_t>(i)] != segment[static_cast<std::size_t>(i - 1)]) continue;
    for (int j = 0; j < k; ++j) {
      sp += geodesic_angle_deg(rp[at(i, j)], rp[at(i - 1, j)]);
      st += geodesic_angle_deg(rt[at(i, j)], rt[at(i - 1, j)]);
    }
    count += k;
  }
  if (count > 0) {
    m.geod_smoothness_pred_deg = sp / static_cast<double>(count);
    m.geod_smoothness_true_deg = st / static_cast<double>(count);
  }
}

}  // namespace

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
  // Every mean below would be 0 over no rows, a perfect score for nothing; callers say first
  // what removed the rows (eval, train, finetune), this is the guard behind them.
  if (pred.rows() == 0) throw ConfigError("angle_metrics: no rows to measure");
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
  add_geodesic_metrics(pred, truth, segment, m);
  return m;
}

nlohmann::json angle_metrics_json(const AngleMetrics& m, const HandLayout& layout) {
  const auto or_null = [](double v) { return std::isnan(v) ? nlohmann::json(nullptr) : nlohmann::json(v); };
  nlohmann::json per = nlohmann::json::array();
  nlohmann::json per_old = nlohmann::json::array();  // the name before it said what it holds
  for (std::size_t j = 0; j < m.mae_deg_per_angle.size(); ++j) {
    const std::string column = layout.angle_column(static_cast<int>(j));
    per.push_back({{"angle", column}, {"mae_deg", m.mae_deg_per_angle[j]}});
    per_old.push_back({{"joint", column}, {"mae_deg", m.mae_deg_per_angle[j]}});
  }
  if (!m.geod_deg_per_joint.empty() &&
      static_cast<int>(m.geod_deg_per_joint.size()) != layout.n_joints()) {
    throw ShapeError("angle_metrics_json: the metrics have " + std::to_string(m.geod_deg_per_joint.size()) +
                     " joints but the layout " + layout.letters() + " has " + std::to_string(layout.n_joints()));
  }
  // "Joint1T": the logged column name without its axis letter, as the PyTorch reference names joints.
  const auto joint_key = [&layout](int j) {
    const std::string c = layout.angle_column(kAnglesPerJoint * j);
    return c.substr(0, c.size() - 1);
  };
  nlohmann::json geod = nlohmann::json::array();
  for (std::size_t j = 0; j < m.geod_deg_per_joint.size(); ++j) {
    const int jj = static_cast<int>(j);
    geod.push_back({{"joint", joint_key(jj)}, {"name", layout.joint_name(jj)},
                    {"geod_deg", m.geod_deg_per_joint[j]}});
  }
  return {{"rows", m.rows},
          {"mae_deg", m.mae_deg},
          {"mae_deg_worst", m.mae_deg_worst},
          {"mae_deg_per_angle", per},
          {"mae_deg_per_joint", per_old},
          {"smoothness_pred_deg", or_null(m.smoothness_pred_deg)},
          {"smoothness_true_deg", or_null(m.smoothness_true_deg)},
          {"geod_deg", m.geod_deg},
          {"geod_deg_p95", m.geod_deg_p95},
          {"geod_deg_worst", m.geod_deg_worst},
          {"geod_deg_worst_joint", m.geod_worst_joint >= 0 ? joint_key(m.geod_worst_joint) : ""},
          {"geod_deg_per_joint", geod},
          {"geod_smoothness_pred_deg", or_null(m.geod_smoothness_pred_deg)},
          {"geod_smoothness_true_deg", or_null(m.geod_smoothness_true_deg)}};
}

}  // namespace handretarget
