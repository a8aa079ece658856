#include "handretarget/nn/batch_norm.h"

#include "handretarget/core/ops/norm.h"

namespace handretarget {

BatchNorm1d::BatchNorm1d(const BatchNormOptions& options)
    : options_(options),
      running_mean_(Matrix::Zero(1, options.features)),
      running_var_(Matrix::Ones(1, options.features)) {
  weight_ = register_parameter("weight", Tensor::constant(1, options.features, 1.0f));
  bias_ = register_parameter("bias", Tensor::zeros(1, options.features));
  register_buffer("running_mean", &running_mean_);
  register_buffer("running_var", &running_var_);
}

Tensor BatchNorm1d::forward(const Tensor& x) {
  return batch_norm(x, weight_, bias_, running_mean_, running_var_, is_training(),
                    options_.momentum, options_.eps);
}

}  // namespace handretarget
