#include "handretarget/core/ops/dropout.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <string>

#include "core/cpu/dispatch.h"
#include "handretarget/core/data_parallel.h"
#include "handretarget/core/errors.h"
#include "handretarget/core/parallel.h"

namespace handretarget {

namespace {
// Parts of at least this many entries: a training batch's mask ([64, 512], ~3 us with AVX-512)
// is generated whole on the caller, shorter than a parallel region on a busy machine.
constexpr long kMaskPartFloats = 1L << 16;
}  // namespace

void dropout_mask(float* mask, Index n, float p, Rng& rng) {
  // Counter-based: entry i's uniform is the i-th output of SplitMix64 (Steele, Lea & Flood 2014)
  // started at one key drawn from rng, i.e. a pure function of (key, i). Unlike one sequential
  // stream it vectorises and splits over threads, and the mask does not depend on how it is
  // split. The test u < p on the top 24 bits, u = k * 2^-24, is k < ceil(p * 2^24) exactly.
  std::uint64_t key = detail::shard_rng_key(rng);
  if (const detail::ShardInfo* shard = detail::current_shard()) {
    // A shard's mask is its part of the whole batch's: the mask's entries per row times the
    // shard's first row. Entry i's counter is key + (i + 1) * gamma (SplitMix64's increment, the
    // kernel's constant), so starting at entry f is the same as adding f * gamma to the key.
    if (shard->rows <= 0 || n % shard->rows != 0) {
      throw ShapeError("dropout: a mask of " + std::to_string(n) + " entries on a shard of " +
                       std::to_string(shard->rows) + " rows; it must be a whole number per row");
    }
    constexpr std::uint64_t kGamma = 0x9e3779b97f4a7c15ULL;
    key += static_cast<std::uint64_t>(shard->first) * static_cast<std::uint64_t>(n / shard->rows) * kGamma;
  }
  const float keep_scale = 1.0f / (1.0f - p);
  const auto threshold = static_cast<std::uint64_t>(std::ceil(p * 0x1.0p24f));
  std::uint32_t keep_bits;
  std::memcpy(&keep_bits, &keep_scale, sizeof keep_bits);
  // The generator runs on the dispatched kernels (core/cpu): 64-bit multiplies vectorise only
  // from AVX-512 on, and the mask is the same bits on every variant.
  const cpu::KernelTable& kt = cpu::kernels();
  parallel_ranges(n, kMaskPartFloats, [=, &kt](long b, long e) { kt.dropout_mask(mask, b, e, key, threshold, keep_bits); });
}

Tensor dropout(const Tensor& x, float p, bool training, Rng& rng) {
  if (!(p >= 0.0f && p < 1.0f)) {
    throw std::invalid_argument("dropout: p must be in [0, 1), got " + std::to_string(p));
  }
  if (!training || p == 0.0f) return x;
  auto mask = std::make_shared<Matrix>(x.rows(), x.cols());
  dropout_mask(mask->data(), mask->size(), p, rng);
  Matrix out(x.rows(), x.cols());
  cpu::kernels().mul(x.value().data(), mask->data(), out.data(), out.size());
  return Tensor::make_result("dropout", std::move(out), {x}, [mask](Inputs& in, const Matrix& g) {
    if (!in[0].requires_grad()) return;
    Matrix d(g.rows(), g.cols());
    cpu::kernels().mul(g.data(), mask->data(), d.data(), d.size());
    in[0].accumulate_grad(d);
  });
}

}  // namespace handretarget
