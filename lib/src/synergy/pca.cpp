#include "handretarget/synergy/pca.h"

#include <cmath>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>

#include "handretarget/core/errors.h"
#include "handretarget/core/shape.h"
#include "handretarget/core/json_reader.h"
#include "handretarget/data/plan_steps.h"

namespace handretarget {

namespace {

std::string shape_str(const Eigen::MatrixXd& m) {
  return "[" + std::to_string(m.rows()) + "," + std::to_string(m.cols()) + "]";
}

}  // namespace

void Pca::fit(const Eigen::MatrixXd& x, const PcaSelection& selection) {
  if (x.rows() < 2 || x.cols() < 1) {
    throw ShapeError("pca.fit: data is " + shape_str(x) + "; needs at least 2 rows and 1 column");
  }
  if (!x.allFinite()) throw ShapeError("pca.fit: data has NaN or Inf values");
  const Index d = x.cols();
  if (selection.n_components > 0 && selection.variance_fraction > 0) {
    throw ConfigError("pca: give either a component count or a variance fraction, not both");
  }
  if (selection.n_components > d) {
    throw ConfigError("pca: " + std::to_string(selection.n_components) + " components requested, the data has " +
                      std::to_string(d) + " columns");
  }
  if (selection.n_components <= 0 && !(selection.variance_fraction > 0 && selection.variance_fraction <= 1)) {
    throw ConfigError("pca: the variance fraction must be in (0, 1], got " +
                      std::to_string(selection.variance_fraction));
  }
  mean_ = x.colwise().mean();
  const Eigen::MatrixXd xc = x.rowwise() - mean_;
  const Eigen::MatrixXd cov = (xc.transpose() * xc) / double(x.rows() - 1);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  if (eig.info() != Eigen::Success) throw ShapeError("pca.fit: the eigen-decomposition did not converge");
  // Eigen sorts ascending; reverse. Rounding can leave tiny negative eigenvalues: clip at 0.
  Eigen::VectorXd values = eig.eigenvalues().reverse().cwiseMax(0.0);
  Eigen::MatrixXd vectors = eig.eigenvectors().rowwise().reverse();  // columns, descending
  const double total = values.sum();
  full_ratio_ = total > 0 ? Eigen::VectorXd(values / total) : Eigen::VectorXd::Zero(d);

  int k = selection.n_components;
  if (k <= 0) {
    // scikit-learn: np.searchsorted(ratio_cumsum, fraction, side="right") + 1, at most d.
    double cum = 0.0;
    k = static_cast<int>(d);
    for (Index i = 0; i < d; ++i) {
      cum += full_ratio_(i);
      if (cum > selection.variance_fraction) {
        k = static_cast<int>(i) + 1;
        break;
      }
    }
  }
  components_.resize(k, d);
  for (int c = 0; c < k; ++c) {
    Eigen::RowVectorXd v = vectors.col(c).transpose();
    Index arg = 0;
    for (Index j = 1; j < d; ++j) {
      if (std::abs(v(j)) > std::abs(v(arg))) arg = j;
    }
    if (v(arg) < 0) v = -v;
    components_.row(c) = v;
  }
  explained_variance_ = values.head(k);
  cache_float();
}

void Pca::cache_float() {
  components_f_ = components_.cast<float>();
  mean_f_ = mean_.cast<float>();
}

Eigen::VectorXd Pca::explained_variance_ratio() const { return full_ratio_.head(n_components()); }

int Pca::components_for_fraction(double fraction) const {
  double cum = 0.0;
  for (Index i = 0; i < full_ratio_.size(); ++i) {
    cum += full_ratio_(i);
    // A little slack so that a fraction met exactly (e.g. 1.0) is not missed by rounding.
    if (cum >= fraction - 1e-12) return static_cast<int>(i) + 1;
  }
  return static_cast<int>(full_ratio_.size());
}

Eigen::MatrixXd Pca::transform(const Eigen::MatrixXd& x) const {
  if (x.cols() != n_features()) {
    throw ShapeError("pca.transform: x is " + shape_str(x) + "; the PCA was fitted on " +
                     std::to_string(n_features()) + " columns");
  }
  return (x.rowwise() - mean_) * components_.transpose();
}

Eigen::MatrixXd Pca::inverse_transform(const Eigen::MatrixXd& z) const {
  if (z.cols() != n_components()) {
    throw ShapeError("pca.inverse_transform: z is " + shape_str(z) + "; the PCA has " +
                     std::to_string(n_components()) + " components");
  }
  return (z * components_).rowwise() + mean_;
}

void Pca::inverse_transform_row(const float* z, float* out) const {
  const Index k = components_f_.rows(), d = components_f_.cols();
  for (Index j = 0; j < d; ++j) out[j] = mean_f_(j);
  for (Index c = 0; c < k; ++c) {
    const float zc = z[c];
    const float* row = components_f_.data() + c * d;
    for (Index j = 0; j < d; ++j) out[j] += zc * row[j];
  }
}

PlanValue Pca::lower_inverse_plan(PlanBuilder& b, const PlanValue& z) const {
  return b.kernel(z, make_combine_rows_kernel(components_f_, Eigen::VectorXf(mean_f_.transpose())));
}

OnnxValue Pca::lower_inverse_onnx(const OnnxValue& z) const {
  OnnxGraph& g = z.graph();
  OnnxGraph::Scope scope(g, "pca_inverse");
  const Index d = components_f_.cols();
  return z.matmul(g.add_matrix("components", components_f_)) +
         g.add_floats("mean", {d}, std::vector<float>(mean_f_.data(), mean_f_.data() + d));
}

nlohmann::json Pca::to_json() const {
  std::vector<double> comp(components_.data(), components_.data() + components_.size());
  // Eigen::MatrixXd is column-major: write row-major explicitly.
  for (Index r = 0; r < components_.rows(); ++r) {
    for (Index c = 0; c < components_.cols(); ++c) {
      comp[static_cast<std::size_t>(r * components_.cols() + c)] = components_(r, c);
    }
  }
  return {{"type", "PCA"},
          {"n_components", n_components()},
          {"n_features", n_features()},
          {"mean", std::vector<double>(mean_.data(), mean_.data() + mean_.size())},
          {"components", comp},
          {"explained_variance",
           std::vector<double>(explained_variance_.data(), explained_variance_.data() + explained_variance_.size())},
          {"full_variance_ratio", std::vector<double>(full_ratio_.data(), full_ratio_.data() + full_ratio_.size())}};
}

Pca Pca::from_json(const nlohmann::json& j, const std::string& path) {
  auto get = [&](const char* key) -> const nlohmann::json& {
    if (!j.is_object() || !j.contains(key)) throw ConfigError(path + ": missing field '" + key + "'");
    return j.at(key);
  };
  Pca p;
  try {
    if (get("type") != "PCA") throw ConfigError(path + ".type: expected \"PCA\", got " + json_excerpt(get("type")));
    const int k = get("n_components").get<int>();
    const int d = get("n_features").get<int>();
    const auto mean = get("mean").get<std::vector<double>>();
    const auto comp = get("components").get<std::vector<double>>();
    const auto ev = get("explained_variance").get<std::vector<double>>();
    const auto ratio = get("full_variance_ratio").get<std::vector<double>>();
    if (k < 1 || d < 1 || k > d) {
      throw ConfigError(path + ": n_components " + std::to_string(k) + " and n_features " + std::to_string(d) +
                        " must satisfy 1 <= k <= d");
    }
    if (mean.size() != std::size_t(d)) throw ConfigError(path + ".mean: expected " + std::to_string(d) + " values");
    if (comp.size() != std::size_t(k) * std::size_t(d)) {
      throw ConfigError(path + ".components: expected " + std::to_string(k) + "x" + std::to_string(d) + " values");
    }
    if (ev.size() != std::size_t(k)) {
      throw ConfigError(path + ".explained_variance: expected " + std::to_string(k) + " values");
    }
    if (ratio.size() != std::size_t(d)) {
      throw ConfigError(path + ".full_variance_ratio: expected " + std::to_string(d) + " values");
    }
    p.mean_ = Eigen::Map<const Eigen::RowVectorXd>(mean.data(), d);
    p.components_.resize(k, d);
    for (int r = 0; r < k; ++r) {
      for (int c = 0; c < d; ++c) p.components_(r, c) = comp[std::size_t(r) * std::size_t(d) + std::size_t(c)];
    }
    p.explained_variance_ = Eigen::Map<const Eigen::VectorXd>(ev.data(), k);
    p.full_ratio_ = Eigen::Map<const Eigen::VectorXd>(ratio.data(), d);
  } catch (const nlohmann::json::exception& e) {
    throw ConfigError(path + ": " + e.what());
  }
  if (!p.mean_.allFinite() || !p.components_.allFinite()) throw ConfigError(path + ": non-finite values");
  p.cache_float();
  return p;
}

}  // namespace handretarget
