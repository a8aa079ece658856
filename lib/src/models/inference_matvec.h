// Packed dense layers for single-sample inference (private to lib/src/models; the tests include
// it to check every kernel against a plain reference).
//
// Why not Eigen's GEMV: at one sample a plan is a chain of matrix-vector products whose weights
// (~0.7 MB for the FCNN) sit in L2, so the time is the rate at which the weights stream in.
// PackedDense stores W [out, in] as panels of kPanel = 16 outputs: panel p is the in x 16 block
// W[16p .. 16p+15, :] transposed, i.e. for each input j the 16 weights of those outputs side by
// side (rows past out are zero). One layer is then a single contiguous stream; for each input
// one 64-byte load meets one broadcast of x[j] in an FMA, and several partial sums over
// interleaved inputs (kSplit) keep independent FMA chains in flight. Bias, a residual add and
// the activation (LeakyReLU or GELU) are applied to the 16 sums before the store, so the output
// is written once. A plan puts all its layers' panels in one PackedArena, in run order.
//
// The kernel is written once (dense_rows) over a small SIMD interface; the interfaces are
// Avx512 (__AVX512F__), Avx2 (__AVX2__ and __FMA__) and Portable (Eigen's float packets, SSE2 on
// plain x86-64; a first version with plain loops over float[16] ran 3x slower than Eigen's GEMV
// there). Native is the widest one the compiler was told it may use. Results depend on the interface only through
// float rounding of the reordered sums; a given build is deterministic (fixed summation order,
// no threads, no runtime dispatch). Nothing here allocates after construction.
#pragma once

#include <algorithm>
#include <cstring>
#include <type_traits>
#include <vector>

#include <Eigen/Core>
#include <unsupported/Eigen/SpecialFunctions>

#if defined(__AVX512F__) || (defined(__AVX2__) && defined(__FMA__))
#include <immintrin.h>
#endif

#include "handretarget/core/tensor.h"

namespace handretarget::inference {

inline constexpr Index kPanel = 16;

// The activation applied to the 16 sums before the store: LeakyReLU with a slope (PyTorch's
// select x > 0 ? x : slope * x), or exact GELU 0.5 x (1 + erf(x / sqrt 2)) with Eigen's float erf,
// the formula of core/ops/activation.cpp. Fusing GELU here lets its arithmetic overlap the loads
// of the next panel instead of running as a separate pass after the layer.
enum class Act { none, leaky_relu, gelu };

inline constexpr float kInvSqrt2 = 0.70710678118654752f;

namespace simd {

// Eigen's packets of type P, kPanel / size(P) of them per panel row: Packet4f (SSE2) on plain
// x86-64, whatever Eigen vectorises for elsewhere, or plain float (16 scalars) with
// EIGEN_DONT_VECTORIZE. Two partial sums at one row: with 4-float packets the 16-float vectors
// already take 4 of the 16 SSE registers each.
// (T names the packet as T::P: a vector type as a template argument itself would drop its
// alignment attribute, -Wignored-attributes.)
template <class T>
struct EigenPackets {
  using P = typename T::P;
  static constexpr const char* name = "eigen-packets";
  static constexpr int kSplit1 = 2;    // partial sums when one row is computed
  static constexpr int kRowBlock = 2;  // rows sharing each weight load when several are
  static constexpr int kSplitRows = 1;
  static constexpr int kSize = Eigen::internal::unpacket_traits<P>::size;
  static constexpr int kN = static_cast<int>(kPanel) / kSize;
  static_assert(kN * kSize == kPanel);
  struct V {
    P p[kN];
  };
  static V zero() {
    V r;
    for (int i = 0; i < kN; ++i) r.p[i] = Eigen::internal::pset1<P>(0.0f);
    return r;
  }
  static V load(const float* a) {
    V r;
    for (int i = 0; i < kN; ++i) r.p[i] = Eigen::internal::ploadu<P>(a + i * kSize);
    return r;
  }
  static V load_n(const float* a, Index n) {
    if (n == kPanel) return load(a);
    float t[kPanel] = {};
    std::memcpy(t, a, sizeof(float) * static_cast<std::size_t>(n));
    return load(t);
  }
  static V fma(const V& w, float x, V acc) {
    const P b = Eigen::internal::pset1<P>(x);
    for (int i = 0; i < kN; ++i) acc.p[i] = Eigen::internal::pmadd(w.p[i], b, acc.p[i]);
    return acc;
  }
  static V add(V a, const V& b) {
    for (int i = 0; i < kN; ++i) a.p[i] = Eigen::internal::padd(a.p[i], b.p[i]);
    return a;
  }
  static V leaky_relu(V a, float slope) {
    using namespace Eigen::internal;
    const P s = pset1<P>(slope), z = pset1<P>(0.0f);
    for (int i = 0; i < kN; ++i) a.p[i] = pselect(pcmp_lt(z, a.p[i]), a.p[i], pmul(a.p[i], s));
    return a;
  }
  static V gelu(V a) {
    using namespace Eigen::internal;
    const P c = pset1<P>(kInvSqrt2), half = pset1<P>(0.5f), one = pset1<P>(1.0f);
    for (int i = 0; i < kN; ++i)
      a.p[i] = pmul(pmul(half, a.p[i]), padd(one, perf(pmul(a.p[i], c))));
    return a;
  }
  static void store_n(float* a, const V& v, Index n) {
    if (n == kPanel) {
      for (int i = 0; i < kN; ++i) Eigen::internal::pstoreu(a + i * kSize, v.p[i]);
      return;
    }
    float t[kPanel];
    for (int i = 0; i < kN; ++i) Eigen::internal::pstoreu(t + i * kSize, v.p[i]);
    std::memcpy(a, t, sizeof(float) * static_cast<std::size_t>(n));
  }
};

// The fallback of builds without AVX2+FMA: Eigen's own float packet (SSE2 on plain x86-64).
struct EigenFloatPacket {
  using P = Eigen::internal::packet_traits<float>::type;
};
using Portable = EigenPackets<EigenFloatPacket>;
// 16 scalars: what a target without SIMD would run (tested on every build).
struct ScalarFloat {
  using P = float;
};
using Scalar = EigenPackets<ScalarFloat>;
#if defined(EIGEN_VECTORIZE_SSE)
// 4-float SSE packets: the plain x86-64 build's Portable, also testable on wider builds.
struct Sse4Float {
  using P = Eigen::internal::Packet4f;
};
using Sse = EigenPackets<Sse4Float>;
#endif

#if defined(__AVX2__) && defined(__FMA__)
// One panel row is two 8-float registers.
struct Avx2 {
  static constexpr const char* name = "avx2";
  static constexpr int kSplit1 = 4;
  static constexpr int kRowBlock = 2;
  static constexpr int kSplitRows = 2;
  struct V {
    __m256 lo, hi;
  };
  static V zero() { return {_mm256_setzero_ps(), _mm256_setzero_ps()}; }
  static V load(const float* p) { return {_mm256_loadu_ps(p), _mm256_loadu_ps(p + 8)}; }
  static V load_n(const float* p, Index n) {
    if (n == kPanel) return load(p);
    alignas(32) float t[kPanel] = {};
    std::memcpy(t, p, sizeof(float) * static_cast<std::size_t>(n));
    return load(t);
  }
  static V fma(const V& w, float x, const V& acc) {
    const __m256 b = _mm256_set1_ps(x);
    return {_mm256_fmadd_ps(w.lo, b, acc.lo), _mm256_fmadd_ps(w.hi, b, acc.hi)};
  }
  static V add(const V& a, const V& b) {
    return {_mm256_add_ps(a.lo, b.lo), _mm256_add_ps(a.hi, b.hi)};
  }
  static __m256 leaky8(__m256 a, __m256 s) {
    const __m256 pos = _mm256_cmp_ps(a, _mm256_setzero_ps(), _CMP_GT_OQ);
    return _mm256_blendv_ps(_mm256_mul_ps(a, s), a, pos);
  }
  static V leaky_relu(const V& a, float slope) {
    const __m256 s = _mm256_set1_ps(slope);
    return {leaky8(a.lo, s), leaky8(a.hi, s)};
  }
  static __m256 gelu8(__m256 a) {
    using namespace Eigen::internal;
    const __m256 e = perf(pmul(a, pset1<Packet8f>(kInvSqrt2)));
    return pmul(pmul(pset1<Packet8f>(0.5f), a), padd(pset1<Packet8f>(1.0f), e));
  }
  static V gelu(const V& a) { return {gelu8(a.lo), gelu8(a.hi)}; }
  static void store_n(float* p, const V& a, Index n) {
    if (n == kPanel) {
      _mm256_storeu_ps(p, a.lo);
      _mm256_storeu_ps(p + 8, a.hi);
      return;
    }
    alignas(32) float t[kPanel];
    _mm256_store_ps(t, a.lo);
    _mm256_store_ps(t + 8, a.hi);
    std::memcpy(p, t, sizeof(float) * static_cast<std::size_t>(n));
  }
};
#endif

#if defined(__AVX512F__)
// One panel row is one register; the last panel of a layer uses masked loads and stores.
struct Avx512 {
  static constexpr const char* name = "avx512";
  static constexpr int kSplit1 = 8;
  static constexpr int kRowBlock = 4;
  static constexpr int kSplitRows = 2;
  using V = __m512;
  static __mmask16 mask(Index n) { return static_cast<__mmask16>((1u << n) - 1u); }
  static V zero() { return _mm512_setzero_ps(); }
  static V load(const float* p) { return _mm512_loadu_ps(p); }
  static V load_n(const float* p, Index n) {
    return n == kPanel ? _mm512_loadu_ps(p) : _mm512_maskz_loadu_ps(mask(n), p);
  }
  static V fma(V w, float x, V acc) { return _mm512_fmadd_ps(w, _mm512_set1_ps(x), acc); }
  static V add(V a, V b) { return _mm512_add_ps(a, b); }
  static V leaky_relu(V a, float slope) {
    const __mmask16 pos = _mm512_cmp_ps_mask(a, _mm512_setzero_ps(), _CMP_GT_OQ);
    return _mm512_mask_blend_ps(pos, _mm512_mul_ps(a, _mm512_set1_ps(slope)), a);
  }
  static V gelu(V a) {
    using namespace Eigen::internal;
    const V e = perf(pmul(a, pset1<Packet16f>(kInvSqrt2)));
    return pmul(pmul(pset1<Packet16f>(0.5f), a), padd(pset1<Packet16f>(1.0f), e));
  }
  static void store_n(float* p, V a, Index n) {
    if (n == kPanel)
      _mm512_storeu_ps(p, a);
    else
      _mm512_mask_storeu_ps(p, mask(n), a);
  }
};
using Native = Avx512;
#elif defined(__AVX2__) && defined(__FMA__)
using Native = Avx2;
#else
using Native = Portable;
#endif

}  // namespace simd

// W [out, in] and b [out] in panel layout (see the top of this file).
struct PackedDense {
  Index in = 0, out = 0;
  Eigen::VectorXf w;  // panels() * in * kPanel, unless moved into a PackedArena
  Eigen::VectorXf b;  // panels() * kPanel, zero past out
  const float* arena_w = nullptr;  // the weights' place in a PackedArena, if moved there

  const float* weights() const { return arena_w != nullptr ? arena_w : w.data(); }
  Index weight_floats() const { return panels() * in * kPanel; }

  PackedDense() = default;
  // weight: [out, in] row-major; bias: out floats, or nullptr for none.
  PackedDense(const Matrix& weight, const float* bias) : in(weight.cols()), out(weight.rows()) {
    w = Eigen::VectorXf::Zero(panels() * in * kPanel);
    b = Eigen::VectorXf::Zero(panels() * kPanel);
    for (Index o = 0; o < out; ++o) {
      const Index p = o / kPanel, lane = o % kPanel;
      for (Index j = 0; j < in; ++j) w(p * in * kPanel + j * kPanel + lane) = weight(o, j);
      if (bias != nullptr) b(o) = bias[o];
    }
  }
  Index panels() const { return (out + kPanel - 1) / kPanel; }
};

// The weights of a plan's layers in one buffer, in the order the plan runs them, so that one
// inference reads one ascending stream. The layers point into the arena afterwards: it must
// outlive them and must not be moved from.
class PackedArena {
 public:
  PackedArena() = default;
  PackedArena(const PackedArena&) = delete;
  PackedArena& operator=(const PackedArena&) = delete;

  void pack(const std::vector<PackedDense*>& layers) {
    Index total = 0;
    for (const PackedDense* l : layers) total += l->weight_floats();
    buf_.resize(total);
    Index at = 0;
    for (PackedDense* l : layers) {
      const Index n = l->weight_floats();  // a multiple of 16: panels stay 64-byte aligned
      std::copy(l->weights(), l->weights() + n, buf_.data() + at);
      l->w.resize(0);
      l->arena_w = buf_.data() + at;
      at += n;
    }
  }

 private:
  Eigen::VectorXf buf_;
};

namespace detail {

// Rows R of x (stride xs) against one panel of in inputs, with K partial sums per row over
// inputs j = k mod K, summed pairwise at the end.
template <class S, int R, int K>
inline void panel_sums(const float* w, Index in, const float* x, Index xs, typename S::V (&out)[R]) {
  static_assert(K == 1 || K == 2 || K == 4 || K == 8);
  using V = typename S::V;
  V acc[R][K];
  for (int r = 0; r < R; ++r)
    for (int k = 0; k < K; ++k) acc[r][k] = S::zero();
  Index j = 0;
  for (; j + K <= in; j += K) {
    for (int k = 0; k < K; ++k) {
      const V wk = S::load(w + (j + k) * kPanel);
      for (int r = 0; r < R; ++r) acc[r][k] = S::fma(wk, x[r * xs + j + k], acc[r][k]);
    }
  }
  for (; j < in; ++j) {
    const V wj = S::load(w + j * kPanel);
    for (int r = 0; r < R; ++r) acc[r][0] = S::fma(wj, x[r * xs + j], acc[r][0]);
  }
  // Halve K times (constant trip counts, so the sums stay in registers).
  if constexpr (K >= 8)
    for (int r = 0; r < R; ++r)
      for (int k = 0; k < 4; ++k) acc[r][k] = S::add(acc[r][k], acc[r][k + 4]);
  if constexpr (K >= 4)
    for (int r = 0; r < R; ++r)
      for (int k = 0; k < 2; ++k) acc[r][k] = S::add(acc[r][k], acc[r][k + 2]);
  if constexpr (K >= 2)
    for (int r = 0; r < R; ++r) acc[r][0] = S::add(acc[r][0], acc[r][1]);
  for (int r = 0; r < R; ++r) out[r] = acc[r][0];
}

// Kept out of line: inlined into a large caller (a microbenchmark's main), GCC 12 spilled the
// partial sums to the stack inside the inner loop (seen with perf annotate).
#if defined(__GNUC__)
#define HANDRETARGET_NOINLINE __attribute__((noinline))
#else
#define HANDRETARGET_NOINLINE
#endif

template <class S, int R, int K>
HANDRETARGET_NOINLINE void dense_block(const PackedDense& d, const float* x, Index xs, float* y,
                                       Index ys, const float* res, Index rs, Act act,
                                       float slope) {
  using V = typename S::V;
  const Index panel_floats = d.in * kPanel;
  for (Index p = 0; p < d.panels(); ++p) {
    const Index o = p * kPanel, n = std::min(kPanel, d.out - o);
    V sums[R];
    panel_sums<S, R, K>(d.weights() + p * panel_floats, d.in, x, xs, sums);
    const V bias = S::load(d.b.data() + o);
    for (int r = 0; r < R; ++r) {
      V v = S::add(sums[r], bias);
      if (res != nullptr) v = S::add(v, S::load_n(res + r * rs + o, n));
      if (act == Act::leaky_relu) v = S::leaky_relu(v, slope);
      else if (act == Act::gelu) v = S::gelu(v);
      S::store_n(y + r * ys + o, v, n);
    }
  }
}

}  // namespace detail

// For each of rows rows t: y_t = act(W x_t + b [+ res_t]), x_t = x + t*xs (d.in floats),
// y_t = y + t*ys and res_t = res + t*rs (d.out floats each; res may be nullptr). y must not
// overlap x; it may be res only if ys == rs (each output is read before it is written).
template <class S = simd::Native>
inline void dense_rows(const PackedDense& d, const float* x, Index rows, Index xs, float* y,
                       Index ys, const float* res = nullptr, Index rs = 0, Act act = Act::none,
                       float slope = 0.0f) {
  if (rows == 1) {
    detail::dense_block<S, 1, S::kSplit1>(d, x, xs, y, ys, res, rs, act, slope);
    return;
  }
  constexpr int B = S::kRowBlock;
  static_assert(B >= 1 && B <= 4);
  Index t = 0;
  for (; t + B <= rows; t += B)
    detail::dense_block<S, B, S::kSplitRows>(d, x + t * xs, xs, y + t * ys, ys,
                                             res ? res + t * rs : nullptr, rs, act, slope);
  // Fewer than B rows left.
  const auto tail = [&](auto r_const) {
    constexpr int R = decltype(r_const)::value;
    detail::dense_block<S, R, S::kSplitRows>(d, x + t * xs, xs, y + t * ys, ys,
                                             res ? res + t * rs : nullptr, rs, act, slope);
  };
  switch (rows - t) {
    case 1: tail(std::integral_constant<int, 1>{}); break;
    case 2: if constexpr (B > 2) tail(std::integral_constant<int, 2>{}); break;
    case 3: if constexpr (B > 3) tail(std::integral_constant<int, 3>{}); break;
    default: break;
  }
}

// One row.
template <class S = simd::Native>
inline void dense(const PackedDense& d, const float* x, float* y, const float* res = nullptr,
                  Act act = Act::none, float slope = 0.0f) {
  dense_rows<S>(d, x, 1, d.in, y, d.out, res, d.out, act, slope);
}

}  // namespace handretarget::inference
