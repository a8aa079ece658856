#include "handretarget/train/ensemble.h"

#include <Eigen/LU>
#include <Eigen/SVD>

#include "handretarget/core/errors.h"
#include "handretarget/data/dataset.h"
#include "handretarget/data/rotation.h"
#include "handretarget/train/trainer.h"

namespace handretarget {

Eigen::Matrix3d chordal_mean(const std::vector<Eigen::Matrix3d>& rotations) {
  if (rotations.empty()) throw ShapeError("chordal_mean: no rotations to average");
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  for (const auto& r : rotations) m += r;
  m /= static_cast<double>(rotations.size());
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  // The singular values are sorted descending, so flipping the last axis changes the polar
  // factor least when U V^T is a reflection.
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

Eigen::MatrixXd chordal_mean_angles(const HandLayout& layout, const std::vector<Eigen::MatrixXd>& member_angles) {
  if (member_angles.empty()) throw ShapeError("chordal_mean_angles: no member predictions");
  const Index n = member_angles.front().rows();
  for (std::size_t k = 0; k < member_angles.size(); ++k) {
    if (member_angles[k].rows() != n || member_angles[k].cols() != layout.n_angles()) {
      throw ShapeError("chordal_mean_angles: member " + std::to_string(k) + " predicts [" +
                       std::to_string(member_angles[k].rows()) + "," + std::to_string(member_angles[k].cols()) +
                       "], expected [" + std::to_string(n) + "," + std::to_string(layout.n_angles()) + "]");
    }
  }
  Eigen::MatrixXd out(n, layout.n_angles());
  std::vector<Eigen::Matrix3d> rs(member_angles.size());
  for (Index i = 0; i < n; ++i) {
    for (int j = 0; j < layout.n_joints(); ++j) {
      for (std::size_t k = 0; k < member_angles.size(); ++k) {
        rs[k] = unity_euler_to_matrix(joint_triple(member_angles[k], i, j));
      }
      out.block<1, 3>(i, 3 * j) = matrix_to_unity_euler(chordal_mean(rs)).transpose();
    }
  }
  return out;
}

namespace {
bool same_weights(const TrainedModel& a, const TrainedModel& b) {
  if (a.model->kind() != b.model->kind()) return false;
  const auto pa = a.model->named_parameters();
  const auto pb = b.model->named_parameters();
  if (pa.size() != pb.size()) return false;
  for (std::size_t i = 0; i < pa.size(); ++i) {
    const Matrix& x = pa[i].second.value();
    const Matrix& y = pb[i].second.value();
    if (pa[i].first != pb[i].first || x.rows() != y.rows() || x.cols() != y.cols() || x != y) return false;
  }
  return true;
}
}  // namespace

EvalReport ensemble_evaluation_report(const std::vector<const TrainedModel*>& models,
                                      const std::vector<std::string>& names, const std::vector<Recording>& recordings,
                                      double zscore_threshold) {
  if (models.empty()) throw ConfigError("eval: no model given");
  const TrainedModel& first = *models.front();
  const auto name = [&](std::size_t k) { return k < names.size() ? names[k] : "model " + std::to_string(k + 1); };
  for (std::size_t k = 1; k < models.size(); ++k) {
    if (!(models[k]->layout == first.layout) || models[k]->context() != first.context()) {
      throw ConfigError("eval: " + name(k) + " has fingers " + models[k]->layout.letters() + " and context " +
                        std::to_string(models[k]->context()) + " but " + name(0) + " has " +
                        first.layout.letters() + " and " + std::to_string(first.context()) +
                        "; an ensemble's members must match");
    }
  }
  // A member given twice (the same path, another spelling of it, a link or a copy) would count
  // twice in the mean and the "ensemble_members" figure: refused by its weights, which two
  // trained models never share.
  for (std::size_t k = 1; k < models.size(); ++k) {
    for (std::size_t j = 0; j < k; ++j) {
      if (same_weights(*models[j], *models[k])) {
        throw ConfigError("eval: " + name(k) + " is the same model as " + name(j) +
                          " (identical weights: the same file, a link or a copy); an ensemble counts each member "
                          "once: give distinct models");
      }
    }
  }
  EvalReport r;
  const Dataset d = evaluation_rows(first, recordings, zscore_threshold, r.dropped_outliers);
  std::vector<Eigen::MatrixXd> member_angles;
  member_angles.reserve(models.size());
  for (const TrainedModel* m : models) member_angles.push_back(m->predict_angles(d.inputs));
  const Eigen::MatrixXd mean = chordal_mean_angles(first.layout, member_angles);
  r.figures = figures_from_angles(first, mean, d, published_mse_weights(first));
  r.ensemble_members = models.size();
  return r;
}

nlohmann::json evaluate_ensemble(const std::vector<const TrainedModel*>& models, const std::vector<std::string>& names,
                                 const std::vector<Recording>& recordings, double zscore_threshold) {
  const EvalReport r = ensemble_evaluation_report(models, names, recordings, zscore_threshold);
  return r.to_json(models.front()->layout);
}

}  // namespace handretarget
