#include "handretarget/core/ops/dropout.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>

#include "handretarget/core/errors.h"

namespace handretarget {

void dropout_mask(float* mask, Index n, float p, Rng& rng) {
  // One 24-bit uniform per entry, the stream every earlier model was trained with. The test
  // u < p on u = k * 2^-24 (k the draw's top 24 bits) is k < ceil(p * 2^24) exactly (p * 2^24
  // is exact in float), so the loop compares integers without a branch, on a local copy of the
  // generator the compiler keeps in registers.
  const float keep_scale = 1.0f / (1.0f - p);
  const auto threshold = static_cast<std::uint64_t>(std::ceil(p * 0x1.0p24f));
  std::uint32_t keep_bits;
  std::memcpy(&keep_bits, &keep_scale, sizeof keep_bits);
  Rng local = rng;
  for (Index i = 0; i < n; ++i) {
    // All ones or all zeros, ANDed with keep_scale's bits: no branch to mispredict on a random
    // decision (GCC turns a ternary or a multiply by the comparison back into a branch).
    const std::uint32_t keep = 0u - static_cast<std::uint32_t>((local.next_u64() >> 40) >= threshold);
    const std::uint32_t bits = keep & keep_bits;
    std::memcpy(mask + i, &bits, sizeof bits);
  }
  rng = local;
}

Tensor dropout(const Tensor& x, float p, bool training, Rng& rng) {
  if (!(p >= 0.0f && p < 1.0f)) {
    throw std::invalid_argument("dropout: p must be in [0, 1), got " + std::to_string(p));
  }
  if (!training || p == 0.0f) return x;
  auto mask = std::make_shared<Matrix>(x.rows(), x.cols());
  dropout_mask(mask->data(), mask->size(), p, rng);
  Matrix out = x.value().cwiseProduct(*mask);
  return Tensor::make_result("dropout", std::move(out), {x}, [mask](Inputs& in, const Matrix& g) {
    in[0].accumulate_grad(g.cwiseProduct(*mask));
  });
}

}  // namespace handretarget
