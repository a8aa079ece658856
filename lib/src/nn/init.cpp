#include "handretarget/nn/init.h"

namespace handretarget {

Matrix uniform_matrix(Index rows, Index cols, float bound, Rng& rng) {
  Matrix m(rows, cols);
  // Row-major fill order, as torch fills a [out,in] weight; the stream itself differs from torch's.
  for (Index i = 0; i < m.size(); ++i) m.data()[i] = (2.0f * rng.uniform_float() - 1.0f) * bound;
  return m;
}

}  // namespace handretarget
