#include "handretarget/core/ops/softmax.h"

#include <memory>

namespace handretarget {

// x:[n,m] -> [n,m]
Tensor softmax_rows(const Tensor& x) {
  // Subtracting the row max keeps exp() in range; the result is unchanged mathematically.
  Matrix y = (x.value().colwise() - x.value().rowwise().maxCoeff()).array().exp().matrix();
  y.array().colwise() /= y.rowwise().sum().array();
  // Backward needs only the output: dx = y * (g - rowsum(g * y)).
  auto saved = std::make_shared<Matrix>(y);
  return Tensor::make_result("softmax_rows", std::move(y), {x},
                             [saved](Inputs& in, const Matrix& g) {
                               const Matrix& s = *saved;
                               Matrix dx = g;
                               dx.colwise() -= g.cwiseProduct(s).rowwise().sum();
                               in[0].accumulate_grad(dx.cwiseProduct(s));
                             });
}

}  // namespace handretarget
