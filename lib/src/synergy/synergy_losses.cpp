#include "handretarget/synergy/synergy_losses.h"

#include "handretarget/core/errors.h"
#include "handretarget/core/ops/elementwise.h"
#include "handretarget/core/ops/matmul.h"
#include "handretarget/core/ops/reduce.h"

namespace handretarget {

PcaProjection::PcaProjection(const Pca& pca) {
  if (!pca.fitted()) throw ConfigError("PcaProjection: the PCA is not fitted");
  mean_ = Tensor(Matrix(pca.mean().cast<float>()));
  c_ = Tensor(Matrix(pca.components().cast<float>()));
  ct_ = Tensor(Matrix(pca.components().transpose().cast<float>()));
}

Tensor PcaProjection::project(const Tensor& x) const {
  if (x.cols() != n_features()) {
    throw ShapeError("pca_project: x is " + x.shape().str() + ", the PCA has " + std::to_string(n_features()) +
                     " features");
  }
  return matmul(sub(x, mean_), ct_);
}

Tensor PcaProjection::reconstruct(const Tensor& z) const {
  if (z.cols() != n_components()) {
    throw ShapeError("pca_reconstruct: z is " + z.shape().str() + ", the PCA has " +
                     std::to_string(n_components()) + " components");
  }
  return add(matmul(z, c_), mean_);
}

Tensor pca_space_mse(const Tensor& pred, const Tensor& target, const PcaProjection& pca) {
  if (pred.shape() != target.shape()) {
    throw ShapeError("pca_space_mse: pred is " + pred.shape().str() + ", target is " + target.shape().str());
  }
  // The mean cancels in the difference, but projecting both keeps the op readable.
  return mse(pca.project(pred), pca.project(target.detach()));
}

Tensor latent_mse(const Tensor& pred, const Tensor& target_latent, const Autoencoder& ae) {
  const Tensor z = ae.encode(pred);
  if (z.shape() != target_latent.shape()) {
    throw ShapeError("latent_mse: encoded pred is " + z.shape().str() + ", target latent is " +
                     target_latent.shape().str());
  }
  return mse(z, target_latent);
}

Tensor range_constraint_loss(const Tensor& y, const RowVector& lo, const RowVector& hi) {
  if (lo.cols() != y.cols() || hi.cols() != y.cols()) {
    throw ShapeError("range_constraint_loss: y is " + y.shape().str() + ", lo has " + std::to_string(lo.cols()) +
                     " and hi " + std::to_string(hi.cols()) + " columns");
  }
  if ((lo.array() > hi.array()).any()) throw ShapeError("range_constraint_loss: lo exceeds hi in some column");
  // lo - y with lo broadcast: computed as -(y - lo), since binary ops broadcast only their b.
  const Tensor under = relu(scale(sub(y, Tensor(Matrix(lo))), -1.0f));
  const Tensor over = relu(sub(y, Tensor(Matrix(hi))));
  return mean(add(square(under), square(over)));
}

}  // namespace handretarget
