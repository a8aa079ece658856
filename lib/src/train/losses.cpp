#include "handretarget/train/losses.h"

#include <algorithm>

#include "handretarget/core/errors.h"
#include "handretarget/core/ops/elementwise.h"
#include "handretarget/core/ops/geometry.h"
#include "handretarget/core/ops/reduce.h"

namespace handretarget {

bool loss_uses_geodesic(LossKind loss) { return loss == LossKind::kGeodesic || loss == LossKind::kMseGeodesic; }

TrainingLoss::TrainingLoss(const TrainConfig& c, const TargetEncoding& encoding,
                           const StandardScaler& scaler)
    : loss_(c.loss), geodesic_(encoding.geodesic_loss()), geodesic_weight_(static_cast<float>(c.geodesic_weight)) {
  if (loss_uses_geodesic(loss_) && geodesic_ == nullptr) {
    throw ConfigError(std::string("training.loss: \"") + enum_name(loss_, kLossNames) +
                      "\" needs a rotation-valued encoding (encoding.name \"rot6d\" or \"quat\"), but the encoding is \"" +
                      encoding.name() + "\"");
  }
  const auto names = encoding.column_names();
  mse_weights_ = RowVector::Ones(static_cast<Index>(names.size()));
  if (loss_ == LossKind::kWeightedMse) {
    for (std::size_t i = 0; i < names.size(); ++i) {
      const std::string& n = names[i];
      if (n.size() > 4 && n.compare(n.size() - 4, 4, ".sin") == 0) {
        mse_weights_(static_cast<Index>(i)) = static_cast<float>(c.sin_weight);
      }
    }
  }
  if (loss_uses_geodesic(loss_)) {
    if (scaler.n_features() != encoding.n_encoded()) {
      throw ConfigError("training.loss: the scaler has " + std::to_string(scaler.n_features()) +
                        " columns but the encoding " + std::to_string(encoding.n_encoded()));
    }
    mean_ = scaler.mean().cast<float>();
    scale_ = scaler.scale().cast<float>();
  }
}

Tensor TrainingLoss::operator()(const Tensor& pred, const Tensor& target) const {
  if (loss_ == LossKind::kWeightedMse) return weighted_mse(pred, target, mse_weights_);
  if (loss_ == LossKind::kMse) return mse(pred, target);
  const Tensor p = unstandardize(pred, mean_, scale_);
  const Tensor t = unstandardize(target.detach(), mean_, scale_);
  const Tensor g = geodesic_(p, t);
  if (loss_ == LossKind::kGeodesic) return g;
  return add(mse(pred, target), scale(g, geodesic_weight_));
}

double TrainingLoss::evaluate(const Matrix& pred, const Matrix& target) const {
  if (pred.rows() != target.rows() || pred.cols() != target.cols()) {
    throw_shape_error("TrainingLoss::evaluate", "pred", {pred.rows(), pred.cols()}, "target",
                      {target.rows(), target.cols()}, "shapes must match");
  }
  if (pred.rows() == 0) return 0.0;
  double mse_part = 0.0;
  if (loss_ != LossKind::kGeodesic) {
    const Eigen::ArrayXXf d2 = (pred - target).array().square();
    mse_part = (d2.rowwise() * mse_weights_.array()).cast<double>().sum() / static_cast<double>(pred.size());
    if (!loss_uses_geodesic(loss_)) return mse_part;
  }
  // Row batches bound the op graph's temporaries; each batch's mean is weighted by its rows.
  constexpr Index kBatch = 4096;
  NoGradGuard no_grad;
  double geo_sum = 0.0;
  for (Index s = 0; s < pred.rows(); s += kBatch) {
    const Index b = std::min(kBatch, pred.rows() - s);
    const Tensor p = unstandardize(Tensor(pred.middleRows(s, b)), mean_, scale_);
    const Tensor t = unstandardize(Tensor(target.middleRows(s, b)), mean_, scale_);
    const Tensor g = geodesic_(p, t);
    geo_sum += double(g.item()) * double(b);
  }
  const double geo = geo_sum / static_cast<double>(pred.rows());
  return loss_ == LossKind::kGeodesic ? geo : mse_part + double(geodesic_weight_) * geo;
}

}  // namespace handretarget
