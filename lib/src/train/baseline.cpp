#include "handretarget/train/baseline.h"

#include <cmath>

#include <Eigen/Dense>

#include "handretarget/core/errors.h"

namespace handretarget {

namespace {
constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

// Glove input (column of the 4-input frame) that drives finger letter L's closure.
int closure_input(char letter) {
  switch (letter) {
    case 'T': return 0;
    case 'I': return 1;
    default: return 2;  // middle, and ring and pinky copy the middle finger
  }
}

Eigen::MatrixXd design(const HandLayout& layout, const Eigen::MatrixXd& inputs, Eigen::Index off,
                       int finger) {
  const char letter = layout.letters()[static_cast<std::size_t>(finger)];
  const Eigen::Index n = inputs.rows();
  Eigen::MatrixXd d(n, 3);
  const Eigen::VectorXd c = inputs.col(off + closure_input(letter));
  d.col(0) = (1.0 - c.array()).matrix();
  d.col(1) = c;
  d.col(2) = letter == 'T' ? Eigen::VectorXd(inputs.col(off + 3)) : Eigen::VectorXd::Zero(n);
  return d;
}
}  // namespace

SdkBlendBaseline SdkBlendBaseline::fit(const HandLayout& layout, const Eigen::MatrixXd& inputs,
                                       const Eigen::MatrixXd& angles, Eigen::Index offset) {
  if (angles.cols() != layout.n_angles() || inputs.rows() != angles.rows() ||
      inputs.cols() < offset + 4) {
    throw ShapeError("SdkBlendBaseline::fit: inputs [" + std::to_string(inputs.rows()) + "," +
                     std::to_string(inputs.cols()) + "] and angles [" +
                     std::to_string(angles.rows()) + "," + std::to_string(angles.cols()) +
                     "] do not fit the layout's " + std::to_string(layout.n_angles()) + " angles");
  }
  SdkBlendBaseline b;
  b.layout_ = layout;
  b.sin_coef_ = Eigen::MatrixXd::Zero(layout.n_angles(), 3);
  b.cos_coef_ = Eigen::MatrixXd::Zero(layout.n_angles(), 3);
  for (int f = 0; f < layout.n_fingers(); ++f) {
    const Eigen::MatrixXd d = design(layout, inputs, offset, f);
    const bool thumb = layout.letters()[static_cast<std::size_t>(f)] == 'T';
    const Eigen::MatrixXd dd = thumb ? d : Eigen::MatrixXd(d.leftCols(2));
    // Small ridge keeps the fit defined when an input never moves (e.g. a constant abduction).
    Eigen::MatrixXd gram = dd.transpose() * dd;
    gram.diagonal().array() += 1e-9 * std::max(1.0, gram.trace());
    const Eigen::LDLT<Eigen::MatrixXd> solver(gram);
    for (int k = 0; k < kAnglesPerFinger; ++k) {
      const int j = f * kAnglesPerFinger + k;
      const Eigen::VectorXd s = (angles.col(j).array() * kDegToRad).sin().matrix();
      const Eigen::VectorXd c = (angles.col(j).array() * kDegToRad).cos().matrix();
      const Eigen::VectorXd cs = solver.solve(dd.transpose() * s);
      const Eigen::VectorXd cc = solver.solve(dd.transpose() * c);
      b.sin_coef_.row(j).head(cs.size()) = cs.transpose();
      b.cos_coef_.row(j).head(cc.size()) = cc.transpose();
    }
  }
  return b;
}

Eigen::MatrixXd SdkBlendBaseline::predict(const Eigen::MatrixXd& inputs, Eigen::Index offset) const {
  Eigen::MatrixXd out(inputs.rows(), layout_.n_angles());
  for (int f = 0; f < layout_.n_fingers(); ++f) {
    const Eigen::MatrixXd d = design(layout_, inputs, offset, f);
    for (int k = 0; k < kAnglesPerFinger; ++k) {
      const int j = f * kAnglesPerFinger + k;
      const Eigen::VectorXd s = d * sin_coef_.row(j).transpose();
      const Eigen::VectorXd c = d * cos_coef_.row(j).transpose();
      for (Eigen::Index i = 0; i < out.rows(); ++i) {
        double deg = std::atan2(s(i), c(i)) / kDegToRad;
        if (deg <= -180.0) deg += 360.0;
        out(i, j) = deg;
      }
    }
  }
  return out;
}

nlohmann::json SdkBlendBaseline::to_json() const {
  nlohmann::json poses = nlohmann::json::array();
  for (int j = 0; j < layout_.n_angles(); ++j) {
    auto pose = [&](int k) {
      return std::atan2(sin_coef_(j, k), cos_coef_(j, k)) / kDegToRad;
    };
    poses.push_back({{"joint", layout_.angle_column(j)},
                     {"open_deg", pose(0)},
                     {"closed_deg", pose(1)}});
  }
  return {{"type", "weart-sdk-blend"}, {"poses", poses}};
}

}  // namespace handretarget
