#include "handretarget/data/scaler.h"

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "handretarget/core/errors.h"
#include "handretarget/core/json_reader.h"

namespace handretarget {

namespace {

Eigen::RowVectorXd vector_from_json(const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_array()) {
    throw ConfigError(std::string("StandardScaler: key '") + key + "' must be an array of numbers");
  }
  Eigen::RowVectorXd v(static_cast<Eigen::Index>(it->size()));
  Eigen::Index k = 0;
  for (const auto& x : *it) {
    if (!x.is_number()) {
      throw ConfigError(std::string("StandardScaler: key '") + key + "' has " + json_excerpt(x) + ", expected a number");
    }
    v(k++) = x.get<double>();
  }
  return v;
}

}  // namespace

StandardScaler::StandardScaler(const Eigen::RowVectorXd& mean, const Eigen::RowVectorXd& scale)
    : mean_(mean), scale_(scale) {
  if (mean_.size() != scale_.size() || mean_.size() == 0) {
    throw ConfigError("StandardScaler: mean has " + std::to_string(mean_.size()) + " values, scale has " +
                      std::to_string(scale_.size()) + "; they must match and be non-empty");
  }
  for (Eigen::Index i = 0; i < mean_.size(); ++i) {
    if (!std::isfinite(mean_(i)) || !std::isfinite(scale_(i)) || !(scale_(i) > 0.0)) {
      throw ConfigError("StandardScaler: column " + std::to_string(i) +
                        ": mean must be finite and scale finite and positive");
    }
  }
}

void StandardScaler::fit(const Eigen::MatrixXd& x) {
  if (x.rows() == 0 || x.cols() == 0) {
    throw ShapeError("StandardScaler::fit: x is [" + std::to_string(x.rows()) + "," +
                     std::to_string(x.cols()) + "]; need at least one row and one column");
  }
  if (!x.allFinite()) {
    for (Eigen::Index c = 0; c < x.cols(); ++c) {
      for (Eigen::Index r = 0; r < x.rows(); ++r) {
        if (!std::isfinite(x(r, c))) {
          throw ShapeError("StandardScaler::fit: x(" + std::to_string(r) + "," + std::to_string(c) +
                           ") is not finite");
        }
      }
    }
  }
  const double n = static_cast<double>(x.rows());
  mean_ = x.colwise().sum() / n;
  scale_.resize(x.cols());
  for (Eigen::Index c = 0; c < x.cols(); ++c) {
    // Two passes: the one-pass formula loses everything for columns like cos(0.5 deg) ~ 0.99996.
    const double var = (x.col(c).array() - mean_(c)).square().sum() / n;
    const double sd = std::sqrt(var);
    // A constant column's computed std is a rounding residue, not 0; sklearn treats it as 0 too.
    const bool constant = !(sd > 10.0 * std::numeric_limits<double>::epsilon() * std::abs(mean_(c)));
    scale_(c) = constant ? 1.0 : sd;
  }
}

void StandardScaler::check(const char* what, const Eigen::MatrixXd& m) const {
  if (!fitted()) throw ShapeError(std::string("StandardScaler::") + what + ": the scaler is not fitted");
  if (m.cols() != mean_.size()) {
    throw ShapeError(std::string("StandardScaler::") + what + ": input is [" + std::to_string(m.rows()) +
                     "," + std::to_string(m.cols()) + "], the scaler has " +
                     std::to_string(mean_.size()) + " columns");
  }
}

Eigen::MatrixXd StandardScaler::transform(const Eigen::MatrixXd& x) const {
  check("transform", x);
  return ((x.rowwise() - mean_).array().rowwise() / scale_.array()).matrix();
}

Eigen::MatrixXd StandardScaler::inverse_transform(const Eigen::MatrixXd& z) const {
  check("inverse_transform", z);
  return ((z.array().rowwise() * scale_.array()).rowwise() + mean_.array()).matrix();
}

void StandardScaler::inverse_transform_row(const float* z, float* out) const {
  for (Eigen::Index i = 0; i < mean_.size(); ++i) {
    out[i] = static_cast<float>(static_cast<double>(z[i]) * scale_(i) + mean_(i));
  }
}

void StandardScaler::transform_row(const float* x, float* out) const {
  for (Eigen::Index i = 0; i < mean_.size(); ++i) {
    out[i] = static_cast<float>((static_cast<double>(x[i]) - mean_(i)) / scale_(i));
  }
}

OnnxValue StandardScaler::lower_inverse_onnx(const OnnxValue& z) const {
  OnnxGraph& g = z.graph();
  OnnxGraph::Scope scope(g, "scaler_inverse");
  const std::int64_t d = mean_.size();
  std::vector<float> scale(static_cast<std::size_t>(d)), mean(static_cast<std::size_t>(d));
  for (std::int64_t i = 0; i < d; ++i) {
    scale[static_cast<std::size_t>(i)] = static_cast<float>(scale_(i));
    mean[static_cast<std::size_t>(i)] = static_cast<float>(mean_(i));
  }
  return z * g.add_floats("scale", {d}, std::move(scale)) + g.add_floats("mean", {d}, std::move(mean));
}

nlohmann::json StandardScaler::to_json() const {
  const std::vector<double> mean(mean_.data(), mean_.data() + mean_.size());
  const std::vector<double> scale(scale_.data(), scale_.data() + scale_.size());
  return {{"type", "StandardScaler"}, {"mean", mean}, {"scale", scale}};
}

StandardScaler StandardScaler::from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw ConfigError("StandardScaler: expected a JSON object");
  const auto type = j.find("type");
  if (type != j.end() && (!type->is_string() || type->get<std::string>() != "StandardScaler")) {
    throw ConfigError("StandardScaler: key 'type' is " + json_excerpt(*type) + ", expected \"StandardScaler\"");
  }
  return StandardScaler(vector_from_json(j, "mean"), vector_from_json(j, "scale"));
}

}  // namespace handretarget
