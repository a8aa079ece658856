// The training loss a config asks for (training.loss), built once per run for its encoding and
// scaler. Both the training step and the per-epoch selection figure use it, so the best epoch is
// chosen on the loss that is trained.
//
//   "weighted_mse"  mean(w * (pred - target)^2) over the standardised targets, w = sin_weight on
//                   every ".sin" column and 1 elsewhere (the published loss).
//   "mse"           the same with w = 1.
//   "geodesic"      mean over rows and joints of the geodesic angle, in RADIANS, between the
//                   rotations decoded from prediction and target (core/ops/geometry.h:
//                   Gram-Schmidt for rot6d, normalisation for quat). Both are un-standardised
//                   first (x * scale + mean), because Gram-Schmidt and normalisation are not
//                   invariant to a per-column affine map.
//   "mse+geodesic"  plain mse + geodesic_weight * geodesic.
// The geodesic is the encoding's own (TargetEncoding::geodesic_loss: rot6d and quat have one).
// With euler-sincos or euler-raw, which have none, a geodesic loss is a ConfigError, not a
// silent fallback: see docs/rotations.md for why.
// Shapes: pred, target [n, n_encoded] -> [1,1].
#pragma once

#include <string>

#include "handretarget/core/tensor.h"
#include "handretarget/data/encoding.h"
#include "handretarget/data/scaler.h"
#include "handretarget/train/config.h"

namespace handretarget {

// Whether training.loss is a geodesic loss ("geodesic" or "mse+geodesic").
bool loss_uses_geodesic(LossKind loss);

class TrainingLoss {
 public:
  // ConfigError naming training.loss for a geodesic loss on an encoding without one. scaler is
  // the fitted scaler of the encoded targets (copied).
  TrainingLoss(const TrainConfig& c, const TargetEncoding& encoding, const StandardScaler& scaler);

  // pred:[n,m] target:[n,m] (standardised) -> [1,1]; target gets no gradient.
  Tensor operator()(const Tensor& pred, const Tensor& target) const;
  // The same value with no graph, in row batches; 0 for no rows. Its MSE part sums the float
  // squared errors in double, as the published code's figure.
  double evaluate(const Matrix& pred, const Matrix& target) const;
  // The MSE part's per-column weights (sin_weight on ".sin" columns for weighted_mse, else 1).
  const RowVector& mse_weights() const { return mse_weights_; }

 private:
  LossKind loss_;
  TargetEncoding::GeodesicLoss geodesic_ = nullptr;  // the encoding's own (data/encoding.h)
  RowVector mse_weights_;  // [1,m]
  RowVector mean_, scale_;
  float geodesic_weight_ = 1.0f;
};

}  // namespace handretarget
