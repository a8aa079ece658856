// The memory floor under the single-prediction rows: one read pass over a buffer of the size of
// a model's weights, with the widest vector loads this CPU has. A plan whose time is close to
// this pass over its own weight bytes is bound by the memory system, not by its arithmetic
// (docs/performance.md: the Transformer streams ~1.9 MB of float32 weights per prediction
// through a 1 MB L2).
#include <benchmark/benchmark.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace {

// Sums the buffer in four independent chains so the adds never limit the loads. GCC vector
// types (unaligned, 4-byte alignment) instead of intrinsics: GCC 12 warns inside
// _mm512_loadu_ps when it is compiled through a target attribute.
#if defined(__x86_64__)
// The loop is written out in each function: a shared template would be compiled without the
// target and lower the wide vectors to SSE.
#define HANDRETARGET_SUM_LANES(BYTES)                                            \
  using V __attribute__((vector_size(BYTES), aligned(4))) = float;               \
  constexpr std::size_t w = (BYTES) / sizeof(float);                             \
  V a0 = {}, a1 = {}, a2 = {}, a3 = {};                                          \
  for (std::size_t i = 0; i + 4 * w <= n; i += 4 * w) {                          \
    a0 += *reinterpret_cast<const V*>(p + i);                                    \
    a1 += *reinterpret_cast<const V*>(p + i + w);                                \
    a2 += *reinterpret_cast<const V*>(p + i + 2 * w);                            \
    a3 += *reinterpret_cast<const V*>(p + i + 3 * w);                            \
  }                                                                              \
  const V a = (a0 + a1) + (a2 + a3);                                             \
  float s = 0.0f;                                                                \
  for (std::size_t k = 0; k < w; ++k) s += a[k];                                 \
  return s

__attribute__((target("avx512f"))) float sum_avx512(const float* p, std::size_t n) { HANDRETARGET_SUM_LANES(64); }
__attribute__((target("avx2"))) float sum_avx2(const float* p, std::size_t n) { HANDRETARGET_SUM_LANES(32); }
#undef HANDRETARGET_SUM_LANES
#endif

float sum_plain(const float* p, std::size_t n) {
  float a[8] = {};
  for (std::size_t i = 0; i + 8 <= n; i += 8) {
    for (int k = 0; k < 8; ++k) a[k] += p[i + static_cast<std::size_t>(k)];
  }
  return a[0] + a[1] + a[2] + a[3] + a[4] + a[5] + a[6] + a[7];
}

void BM_StreamRead(benchmark::State& state) {
  const std::size_t n = static_cast<std::size_t>(state.range(0)) * 1024 / sizeof(float);
  std::vector<float> buf(n);
  for (std::size_t i = 0; i < n; ++i) buf[i] = static_cast<float>(i % 7) * 1e-3f;
  float (*sum)(const float*, std::size_t) = sum_plain;
  const char* isa = "plain";
#if defined(__x86_64__)
  if (__builtin_cpu_supports("avx512f")) {
    sum = sum_avx512;
    isa = "avx512";
  } else if (__builtin_cpu_supports("avx2")) {
    sum = sum_avx2;
    isa = "avx2";
  }
#endif
  state.SetLabel(isa);
  for (auto _ : state) {
    float s = sum(buf.data(), n);
    benchmark::DoNotOptimize(s);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(n * sizeof(float)));
}
// KiB: inside L2 (512), L2's size (1024), the Transformer plan's weights (1890: 483k floats at
// context 1), a size that only L3 holds (8192).
BENCHMARK(BM_StreamRead)->ArgName("KiB")->Arg(512)->Arg(1024)->Arg(1890)->Arg(8192);

}  // namespace
