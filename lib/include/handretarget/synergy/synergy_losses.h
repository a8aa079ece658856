// Synergy losses: MSE in PCA space, MSE in a frozen autoencoder's latent space, and the
// range-constraint penalty. All return [1,1] and are built from differentiable core ops, so
// gradients reach the prediction; the PCA matrices, the autoencoder's weights and the bounds
// are constants and get no gradient.
#pragma once

#include "handretarget/core/tensor.h"
#include "handretarget/synergy/autoencoder.h"
#include "handretarget/synergy/pca.h"

namespace handretarget {

// The PCA as float constants for use in a graph (built once, reused every batch).
class PcaProjection {
 public:
  explicit PcaProjection(const Pca& pca);
  // x:[n,d] -> [n,k]   (x - mean) C^T, a matmul with a constant matrix
  Tensor project(const Tensor& x) const;
  // z:[n,k] -> [n,d]   z C + mean
  Tensor reconstruct(const Tensor& z) const;
  Index n_features() const { return ct_.rows(); }
  Index n_components() const { return ct_.cols(); }

 private:
  Tensor mean_;  // [1,d]
  Tensor ct_;    // [d,k]
  Tensor c_;     // [k,d]
};

// pred:[n,d] target:[n,d] -> [1,1]   mean((project(pred) - project(target))^2) over n*k entries
Tensor pca_space_mse(const Tensor& pred, const Tensor& target, const PcaProjection& pca);

// pred:[n,in] target_latent:[n,L] -> [1,1]   mean((ae.encode(pred) - target_latent)^2); freeze
// the autoencoder first (set_frozen) so its weights collect no gradient.
Tensor latent_mse(const Tensor& pred, const Tensor& target_latent, const Autoencoder& ae);

// y:[n,m] lo:[1,m] hi:[1,m] -> [1,1]   mean over rows and components of
// ReLU(lo - y)^2 + ReLU(y - hi)^2: zero inside the box, quadratic outside. ShapeError if the
// widths disagree or lo > hi somewhere.
Tensor range_constraint_loss(const Tensor& y, const RowVector& lo, const RowVector& hi);

}  // namespace handretarget
