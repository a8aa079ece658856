#include "handretarget/core/ops/dropout.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>

#include "handretarget/core/errors.h"
#include "handretarget/core/parallel.h"

namespace handretarget {

namespace {

// Entries [b, e) of the mask. A function of plain values, so that GCC vectorises it (8 lanes of
// 64-bit multiplies with AVX-512): written inside the lambda, the lambda object's fields could
// alias the stores and the loop stayed scalar.
void fill_mask(float* mask, long b, long e, std::uint64_t key, std::uint64_t threshold,
               std::uint32_t keep_bits) {
  for (long i = b; i < e; ++i) {
    std::uint64_t z = key + static_cast<std::uint64_t>(i + 1) * 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    // All ones or all zeros, ANDed with keep_scale's bits: no branch on a random decision
    // (GCC turns a ternary on the comparison back into one).
    const std::uint32_t keep = 0u - static_cast<std::uint32_t>((z >> 40) >= threshold);
    const std::uint32_t bits = keep & keep_bits;
    std::memcpy(mask + i, &bits, sizeof bits);
  }
}

}  // namespace

void dropout_mask(float* mask, Index n, float p, Rng& rng) {
  // Counter-based: entry i's uniform is the i-th output of SplitMix64 (Steele, Lea & Flood 2014)
  // started at one key drawn from rng, i.e. a pure function of (key, i). Unlike one sequential
  // stream it vectorises and splits over threads, and the mask does not depend on how it is
  // split. The test u < p on the top 24 bits, u = k * 2^-24, is k < ceil(p * 2^24) exactly.
  const std::uint64_t key = rng.next_u64();
  const float keep_scale = 1.0f / (1.0f - p);
  const auto threshold = static_cast<std::uint64_t>(std::ceil(p * 0x1.0p24f));
  std::uint32_t keep_bits;
  std::memcpy(&keep_bits, &keep_scale, sizeof keep_bits);
  parallel_ranges(n, 8192, [=](long b, long e) { fill_mask(mask, b, e, key, threshold, keep_bits); });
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
