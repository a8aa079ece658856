// Principal component analysis of the (encoded, standardised) training targets, in double.
//
// fit() centres the rows, forms the sample covariance (ddof 1, as scikit-learn) and takes its
// eigen-decomposition (Eigen::SelfAdjointEigenSolver); components are sorted by decreasing
// variance. Shapes: x:[N, d] -> z:[N, k], components:[k, d] with orthonormal rows.
//   transform(x)         = (x - mean) * components^T
//   inverse_transform(z) = z * components + mean
// Number of components: a count, or the smallest k whose cumulative explained-variance ratio
// exceeds a fraction (scikit-learn's PCA(n_components=0.995): searchsorted(cumsum, f, "right")+1).
// Sign convention (deterministic, as scikit-learn >= 1.5's svd_flip on components): in every
// component the entry of largest absolute value is positive (on a tie, the lowest column index).
// Throws ShapeError for wrong widths or non-finite data, ConfigError for a bad selection or
// a bad JSON record (naming the field).
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "handretarget/core/inference_plan.h"
#include "handretarget/core/onnx_graph.h"

namespace handretarget {

struct PcaSelection {
  int n_components = 0;           // > 0: exactly this many (at most d)
  double variance_fraction = 0.0; // in (0, 1]: smallest k whose cumulative ratio exceeds it
};

class Pca {
 public:
  Pca() = default;
  // x:[N, d], N >= 2.
  void fit(const Eigen::MatrixXd& x, const PcaSelection& selection);

  // x:[N, d] -> [N, k]
  Eigen::MatrixXd transform(const Eigen::MatrixXd& x) const;
  // z:[N, k] -> [N, d]
  Eigen::MatrixXd inverse_transform(const Eigen::MatrixXd& z) const;
  // One row in float, no allocation (the predictor's hot path): z has k floats, out d floats.
  void inverse_transform_row(const float* z, float* out) const;
  // inverse_transform as ONNX nodes: z:[N, k] -> z * components + mean (MatMul, Add; the float
  // copies inverse_transform_row uses).
  OnnxValue lower_inverse_onnx(const OnnxValue& z) const;
  // inverse_transform_row as a plan step (combine_rows, data/plan_steps.h), bit for bit.
  PlanValue lower_inverse_plan(PlanBuilder& b, const PlanValue& z) const;

  bool fitted() const { return components_.rows() > 0; }
  int n_components() const { return static_cast<int>(components_.rows()); }
  int n_features() const { return static_cast<int>(mean_.size()); }
  const Eigen::RowVectorXd& mean() const { return mean_; }
  const Eigen::MatrixXd& components() const { return components_; }   // [k, d]
  // Variances (ddof 1) of the kept components, and their share of the total variance.
  const Eigen::VectorXd& explained_variance() const { return explained_variance_; }
  Eigen::VectorXd explained_variance_ratio() const;
  // Ratios of all d components (for cumulative-variance plots), decreasing.
  const Eigen::VectorXd& full_variance_ratio() const { return full_ratio_; }
  // Smallest k whose cumulative ratio over all d components reaches fraction (>=), for reports.
  int components_for_fraction(double fraction) const;

  // {"type": "PCA", "mean", "components" (row-major), "explained_variance", "full_variance_ratio"}
  nlohmann::json to_json() const;
  static Pca from_json(const nlohmann::json& j, const std::string& path = "pca");

 private:
  void cache_float();

  Eigen::RowVectorXd mean_;
  Eigen::MatrixXd components_;
  Eigen::VectorXd explained_variance_;
  Eigen::VectorXd full_ratio_;
  // float copies for inverse_transform_row
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> components_f_;
  Eigen::Matrix<float, 1, Eigen::Dynamic> mean_f_;
};

}  // namespace handretarget
