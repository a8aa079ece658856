// The hot kernels, compiled once per instruction set (lib/src/core/sources.cmake): the build
// defines HANDRETARGET_KERNEL_VARIANT (0 baseline x86-64, 1 x86-64-v3, 2 x86-64-v4) and passes
// the matching -march. Everything but the one entry function lives in an anonymous namespace and
// uses no header but kernels.h (plain declarations): GCC vector extensions of the variant's
// register width, plain loops, and builtins, so no function here can be merged by the linker
// with a copy compiled for another instruction set (kernels.h says why that matters).
#include "kernels.h"

#if !defined(HANDRETARGET_KERNEL_VARIANT)
#error "compile with -DHANDRETARGET_KERNEL_VARIANT=0|1|2 (lib/src/core/sources.cmake)"
#endif

namespace handretarget::cpu {
namespace {

#if HANDRETARGET_KERNEL_VARIANT == 0
constexpr const char* kName = "baseline";
constexpr int kW = 4;      // floats per register: SSE2
constexpr int kSplit1 = 2;  // dense: partial sums per output panel, one row
constexpr int kRowBlock = 2;
constexpr int kSplitRows = 1;
#elif HANDRETARGET_KERNEL_VARIANT == 1
constexpr const char* kName = "avx2";
constexpr int kW = 8;
constexpr int kMr = 6;  // 12 accumulators of 16 ymm
constexpr int kSplit1 = 4;
constexpr int kRowBlock = 2;
constexpr int kSplitRows = 2;
#elif HANDRETARGET_KERNEL_VARIANT == 2
constexpr const char* kName = "avx512";
constexpr int kW = 16;
constexpr int kMr = 8;  // 16 accumulators of 32 zmm; 8 divides the batch of 64 and most widths
constexpr int kSplit1 = 8;
constexpr int kRowBlock = 4;
constexpr int kSplitRows = 2;
#else
#error "unknown HANDRETARGET_KERNEL_VARIANT"
#endif

typedef float vec __attribute__((vector_size(kW * 4)));
typedef float vecu __attribute__((vector_size(kW * 4), aligned(4)));  // for unaligned access
typedef int veci __attribute__((vector_size(kW * 4)));

#define HR_INLINE inline __attribute__((always_inline))

HR_INLINE long min_l(long a, long b) { return a < b ? a : b; }
HR_INLINE vec splat(float x) { return vec{} + x; }
HR_INLINE vec loadu(const float* p) { return *reinterpret_cast<const vecu*>(p); }
HR_INLINE void storeu(float* p, vec v) { *reinterpret_cast<vecu*>(p) = v; }

// ---------------------------------------------------------------------------------------------
#if HANDRETARGET_KERNEL_VARIANT > 0
// GEMM (AVX2 and AVX-512 only: at SSE2 width Eigen's product, which dispatch.cpp runs for
// baseline, was faster than this kernel). op(A) packed in panels of kMr rows (k-major), op(B) in panels of kNr columns, and a
// kMr x kNr register tile per (row panel, column panel). k is cut into blocks of kKc so that a
// packed B panel (kKc x kNr floats) stays in L1 while the row panels stream past it.

constexpr int kNv = 2;  // registers per tile row
constexpr int kNr = kNv * kW;
constexpr long kKc = 256;

HR_INLINE long round_up(long x, long m) { return (x + m - 1) / m * m; }

long gemm_work_floats(long m, long n, long k) {
  (void)n;
  const long kc = min_l(k, kKc);
  return round_up(round_up(m, kMr) * kc, 16) + kNr * kc;
}

// Rows i0 .. i0+kMr of op(A), columns p0 .. p0+kc, as kc groups of kMr (zero past m).
void pack_a(bool trans, const float* a, long lda, long m, long i0, long p0, long kc, float* dst) {
  const long rows = min_l(kMr, m - i0);
  if (!trans) {
    for (long r = 0; r < rows; ++r) {
      const float* src = a + (i0 + r) * lda + p0;
      for (long p = 0; p < kc; ++p) dst[p * kMr + r] = src[p];
    }
  } else {
    for (long p = 0; p < kc; ++p) {
      const float* src = a + (p0 + p) * lda + i0;
      for (long r = 0; r < rows; ++r) dst[p * kMr + r] = src[r];
    }
  }
  for (long r = rows; r < kMr; ++r)
    for (long p = 0; p < kc; ++p) dst[p * kMr + r] = 0.0f;
}

// In-register transpose of kW x kW floats: at each stage H the off-diagonal H x H blocks of
// every 2H x 2H block swap (element (i, l) moves to (i ^ H, l ^ H) when bit H of i and l differ),
// so after the stages for every bit each (i, l) is at (l, i).
template <int H>
HR_INLINE void swap_blocks(vec& a, vec& b) {
  veci lo, hi;
  for (int l = 0; l < kW; ++l) {
    lo[l] = (l & H) == 0 ? l : kW + l - H;
    hi[l] = (l & H) == 0 ? l + H : kW + l;
  }
#if defined(__clang__)
  // clang has no __builtin_shuffle; the indices are constants after unrolling, so this loop
  // becomes the same two-register shuffles.
  vec na, nb;
  for (int l = 0; l < kW; ++l) {
    na[l] = lo[l] < kW ? a[lo[l]] : b[lo[l] - kW];
    nb[l] = hi[l] < kW ? a[hi[l]] : b[hi[l] - kW];
  }
#else
  const vec na = __builtin_shuffle(a, b, lo), nb = __builtin_shuffle(a, b, hi);
#endif
  a = na;
  b = nb;
}
template <int H>
HR_INLINE void transpose_stage(vec (&r)[kW]) {
  for (int i = 0; i < kW; ++i)
    if ((i & H) == 0) swap_blocks<H>(r[i], r[i + H]);
}
HR_INLINE void transpose(vec (&r)[kW]) {
  if constexpr (kW >= 16) transpose_stage<8>(r);
  transpose_stage<4>(r);
  transpose_stage<2>(r);
  transpose_stage<1>(r);
}

// Columns j0 .. j0+kNr of op(B), rows p0 .. p0+kc, as kc groups of kNr (zero past n). The
// transposed case (linear's forward, B = W) moves kW x kW blocks through registers: element by
// element it was half of the packing time of an FCNN epoch (strided scalar stores).
void pack_b(bool trans, const float* b, long ldb, long n, long j0, long p0, long kc, float* dst) {
  const long cols = min_l(kNr, n - j0);
  if (!trans) {
    for (long p = 0; p < kc; ++p) {
      const float* src = b + (p0 + p) * ldb + j0;
      float* d = dst + p * kNr;
      if (cols == kNr) {
        for (int v = 0; v < kNv; ++v) storeu(d + v * kW, loadu(src + v * kW));
      } else {
        for (long j = 0; j < cols; ++j) d[j] = src[j];
        for (long j = cols; j < kNr; ++j) d[j] = 0.0f;
      }
    }
  } else {
    long p = 0;
    for (; p + kW <= kc; p += kW) {
      for (int v = 0; v < kNv; ++v) {
        vec r[kW];
        for (int i = 0; i < kW; ++i) {
          const long j = v * kW + i;
          r[i] = j < cols ? loadu(b + (j0 + j) * ldb + p0 + p) : vec{};
        }
        transpose(r);
        for (int q = 0; q < kW; ++q)
          *reinterpret_cast<vec*>(dst + (p + q) * kNr + v * kW) = r[q];
      }
    }
    for (; p < kc; ++p) {
      for (long j = 0; j < cols; ++j) dst[p * kNr + j] = b[(j0 + j) * ldb + p0 + p];
      for (long j = cols; j < kNr; ++j) dst[p * kNr + j] = 0.0f;
    }
  }
}

void micro_tile(long kc, const float* __restrict ap, const float* __restrict bp, float* c,
                long ldc, long rows, long cols, bool add) {
  vec acc[kMr][kNv];
#pragma GCC unroll 16
  for (int r = 0; r < kMr; ++r)
#pragma GCC unroll 4
    for (int v = 0; v < kNv; ++v) acc[r][v] = vec{};
  for (long p = 0; p < kc; ++p) {
    vec bv[kNv];
#pragma GCC unroll 4
    for (int v = 0; v < kNv; ++v) bv[v] = *reinterpret_cast<const vec*>(bp + p * kNr + v * kW);
#pragma GCC unroll 16
    for (int r = 0; r < kMr; ++r) {
      const vec a = splat(ap[p * kMr + r]);
#pragma GCC unroll 4
      for (int v = 0; v < kNv; ++v) acc[r][v] += a * bv[v];
    }
  }
  if (rows == kMr && cols == kNr) {
#pragma GCC unroll 16
    for (int r = 0; r < kMr; ++r)
#pragma GCC unroll 4
      for (int v = 0; v < kNv; ++v) {
        float* dst = c + r * ldc + v * kW;
        storeu(dst, add ? loadu(dst) + acc[r][v] : acc[r][v]);
      }
    return;
  }
  for (long r = 0; r < rows; ++r) {
    float t[kNr];
    for (int v = 0; v < kNv; ++v) storeu(t + v * kW, acc[r][v]);
    float* dst = c + r * ldc;
    for (long j = 0; j < cols; ++j) dst[j] = add ? dst[j] + t[j] : t[j];
  }
}

void gemm(bool trans_a, bool trans_b, long m, long n, long k, const float* a, long lda,
          const float* b, long ldb, float* c, long ldc, bool accumulate, float* work) {
  if (m <= 0 || n <= 0) return;
  if (k <= 0) {
    if (!accumulate)
      for (long i = 0; i < m; ++i)
        for (long j = 0; j < n; ++j) c[i * ldc + j] = 0.0f;
    return;
  }
  const long mp = round_up(m, kMr);
  for (long p0 = 0; p0 < k; p0 += kKc) {
    const long kc = min_l(kKc, k - p0);
    float* apack = work;
    float* bpack = work + round_up(mp * kc, 16);  // 64-byte aligned: the tile loads B aligned
    for (long i0 = 0; i0 < m; i0 += kMr) pack_a(trans_a, a, lda, m, i0, p0, kc, apack + i0 * kc);
    const bool add = accumulate || p0 > 0;
    for (long j0 = 0; j0 < n; j0 += kNr) {
      pack_b(trans_b, b, ldb, n, j0, p0, kc, bpack);
      const long cols = min_l(kNr, n - j0);
      for (long i0 = 0; i0 < m; i0 += kMr) {
        micro_tile(kc, apack + i0 * kc, bpack, c + i0 * ldc + j0, ldc, min_l(kMr, m - i0), cols,
                   add);
      }
    }
  }
}

#endif  // HANDRETARGET_KERNEL_VARIANT > 0

// ---------------------------------------------------------------------------------------------
// Dense layers of the inference plans: panels of 16 outputs, each the in x 16 block of W^T.

constexpr long kPanel = 16;
constexpr int kPv = kPanel / kW;  // registers per panel row

struct Panel {
  vec v[kPv];
};

HR_INLINE Panel pzero() {
  Panel r;
  for (int i = 0; i < kPv; ++i) r.v[i] = vec{};
  return r;
}
HR_INLINE Panel pload(const float* p) {
  Panel r;
  for (int i = 0; i < kPv; ++i) r.v[i] = loadu(p + i * kW);
  return r;
}
HR_INLINE Panel pload_n(const float* p, long n) {
  if (n == kPanel) return pload(p);
  float t[kPanel] = {};
  for (long i = 0; i < n; ++i) t[i] = p[i];
  return pload(t);
}
HR_INLINE void pstore_n(float* p, const Panel& a, long n) {
  if (n == kPanel) {
    for (int i = 0; i < kPv; ++i) storeu(p + i * kW, a.v[i]);
    return;
  }
  float t[kPanel];
  for (int i = 0; i < kPv; ++i) storeu(t + i * kW, a.v[i]);
  for (long i = 0; i < n; ++i) p[i] = t[i];
}
HR_INLINE void pfma(Panel& acc, const Panel& w, float x) {
  const vec b = splat(x);
  for (int i = 0; i < kPv; ++i) acc.v[i] += w.v[i] * b;
}
HR_INLINE void padd(Panel& a, const Panel& b) {
  for (int i = 0; i < kPv; ++i) a.v[i] += b.v[i];
}

// Eigen 3.4's generic_fast_erf_float (the rational approximation core/ops/activation.cpp uses
// through Eigen's erf), written out on this file's vectors so the plans' fused GELU matches the
// training graph's to float rounding.
HR_INLINE vec erf_v(vec x) {
  const vec hi = splat(4.0f), lo = splat(-4.0f);
  x = x < hi ? x : hi;
  x = x > lo ? x : lo;
  const vec x2 = x * x;
  vec p = x2 * -2.72614225801306e-10f + 2.77068142495902e-08f;
  p = x2 * p + -2.10102402082508e-06f;
  p = x2 * p + -5.69250639462346e-05f;
  p = x2 * p + -7.34990630326855e-04f;
  p = x2 * p + -2.95459980854025e-03f;
  p = x2 * p + -1.60960333262415e-02f;
  p = x * p;
  vec q = x2 * -1.45660718464996e-05f + -2.13374055278905e-04f;
  q = x2 * q + -1.68282697438203e-03f;
  q = x2 * q + -7.37332916720468e-03f;
  q = x2 * q + -1.42647390514189e-02f;
  return p / q;
}

HR_INLINE void pact(Panel& a, KernelAct act, float slope) {
  if (act == KernelAct::leaky_relu) {
    const vec s = splat(slope), z = vec{};
    for (int i = 0; i < kPv; ++i) a.v[i] = a.v[i] > z ? a.v[i] : a.v[i] * s;
  } else if (act == KernelAct::gelu) {
    const vec c = splat(0.70710678118654752f), half = splat(0.5f), one = splat(1.0f);
    for (int i = 0; i < kPv; ++i) a.v[i] = half * a.v[i] * (one + erf_v(a.v[i] * c));
  }
}

// Rows R of x (stride xs) against one panel, K partial sums per row over inputs j = k mod K,
// summed pairwise at the end (the order the Eigen-packet kernels it replaces used).
template <int R, int K>
HR_INLINE void panel_sums(const float* w, long in, const float* x, long xs, Panel (&out)[R]) {
  Panel acc[R][K];
  for (int r = 0; r < R; ++r)
    for (int k = 0; k < K; ++k) acc[r][k] = pzero();
  long j = 0;
  for (; j + K <= in; j += K) {
    for (int k = 0; k < K; ++k) {
      const Panel wk = pload(w + (j + k) * kPanel);
      for (int r = 0; r < R; ++r) pfma(acc[r][k], wk, x[r * xs + j + k]);
    }
  }
  for (; j < in; ++j) {
    const Panel wj = pload(w + j * kPanel);
    for (int r = 0; r < R; ++r) pfma(acc[r][0], wj, x[r * xs + j]);
  }
  if constexpr (K >= 8)
    for (int r = 0; r < R; ++r)
      for (int k = 0; k < 4; ++k) padd(acc[r][k], acc[r][k + 4]);
  if constexpr (K >= 4)
    for (int r = 0; r < R; ++r)
      for (int k = 0; k < 2; ++k) padd(acc[r][k], acc[r][k + 2]);
  if constexpr (K >= 2)
    for (int r = 0; r < R; ++r) padd(acc[r][0], acc[r][1]);
  for (int r = 0; r < R; ++r) out[r] = acc[r][0];
}

// Out of line per (R, K): inlined into one large function, GCC spilled the partial sums.
template <int R, int K>
__attribute__((noinline)) void dense_block(const float* w, const float* bias, long in, long out,
                                           const float* x, long xs, float* y, long ys,
                                           const float* res, long rs, KernelAct act, float slope) {
  const long panels = (out + kPanel - 1) / kPanel, panel_floats = in * kPanel;
  for (long p = 0; p < panels; ++p) {
    const long o = p * kPanel, n = min_l(kPanel, out - o);
    Panel sums[R];
    panel_sums<R, K>(w + p * panel_floats, in, x, xs, sums);
    const Panel b = pload(bias + o);
    for (int r = 0; r < R; ++r) {
      Panel v = sums[r];
      padd(v, b);
      if (res != nullptr) padd(v, pload_n(res + r * rs + o, n));
      pact(v, act, slope);
      pstore_n(y + r * ys + o, v, n);
    }
  }
}

void dense_rows(const float* w, const float* bias, long in, long out, const float* x, long rows,
                long xs, float* y, long ys, const float* res, long rs, KernelAct act,
                float slope) {
  if (rows == 1) {
    dense_block<1, kSplit1>(w, bias, in, out, x, xs, y, ys, res, rs, act, slope);
    return;
  }
  long t = 0;
  for (; t + kRowBlock <= rows; t += kRowBlock)
    dense_block<kRowBlock, kSplitRows>(w, bias, in, out, x + t * xs, xs, y + t * ys, ys,
                                       res ? res + t * rs : nullptr, rs, act, slope);
  for (; t < rows; ++t)  // fewer than kRowBlock rows left
    dense_block<1, kSplitRows>(w, bias, in, out, x + t * xs, xs, y + t * ys, ys,
                               res ? res + t * rs : nullptr, rs, act, slope);
}

// ---------------------------------------------------------------------------------------------
// Elementwise passes: plain loops the compiler vectorises at the variant's width.

void fill_rows(float* c, long rows, long cols, long ldc, const float* row) {
  for (long r = 0; r < rows; ++r)
    for (long j = 0; j < cols; ++j) c[r * ldc + j] = row[j];
}

void leaky_relu(float* c, long rows, long cols, long ldc, float slope) {
  for (long r = 0; r < rows; ++r) {
    float* x = c + r * ldc;
    for (long j = 0; j < cols; ++j) x[j] = x[j] > 0.0f ? x[j] : x[j] * slope;
  }
}

void leaky_relu_backward(const float* out, const float* g, float* d, long n, float slope) {
  for (long i = 0; i < n; ++i) d[i] = out[i] > 0.0f ? g[i] : g[i] * slope;
}

// ---------------------------------------------------------------------------------------------

void adam(float* w, float* m, float* v, const float* g, long n, float b1, float b2, float wd,
          float step_size, float inv_sqrt_bc2, float eps) {
  // Built with -fno-math-errno, so the square root vectorises.
  for (long i = 0; i < n; ++i) {
    const float gi = g[i] + wd * w[i];
    const float mi = b1 * m[i] + (1.0f - b1) * gi;
    const float vi = b2 * v[i] + (1.0f - b2) * gi * gi;
    m[i] = mi;
    v[i] = vi;
    w[i] -= step_size * mi / (__builtin_sqrtf(vi) * inv_sqrt_bc2 + eps);
  }
}

// ---------------------------------------------------------------------------------------------
// BatchNorm1d in training: every statistic is per column, so the loops run over rows with the
// columns in the vector lanes; each column's sums keep the rows' order, whatever the width.

void column_mean_var(const float* __restrict x, long n, long c, long ld, float* __restrict mean,
                     float* __restrict var) {
  const float nf = static_cast<float>(n);  // divided by, as Eigen's mean() did
  for (long j = 0; j < c; ++j) mean[j] = 0.0f;
  for (long r = 0; r < n; ++r) {
    const float* xr = x + r * ld;
    for (long j = 0; j < c; ++j) mean[j] += xr[j];
  }
  for (long j = 0; j < c; ++j) {
    mean[j] /= nf;
    var[j] = 0.0f;
  }
  for (long r = 0; r < n; ++r) {
    const float* xr = x + r * ld;
    for (long j = 0; j < c; ++j) {
      const float d = xr[j] - mean[j];
      var[j] += d * d;
    }
  }
  for (long j = 0; j < c; ++j) var[j] /= nf;
}

void batch_norm_apply(const float* __restrict x, long n, long c, long ld,
                      const float* __restrict mean, const float* __restrict rstd,
                      const float* __restrict gamma, const float* __restrict beta,
                      float* __restrict xhat, float* __restrict out) {
  for (long r = 0; r < n; ++r) {
    const float* xr = x + r * ld;
    float* o = out + r * ld;
    if (xhat != nullptr) {
      float* h = xhat + r * ld;
      for (long j = 0; j < c; ++j) {
        const float v = (xr[j] - mean[j]) * rstd[j];
        h[j] = v;
        o[j] = v * gamma[j] + beta[j];
      }
    } else {
      for (long j = 0; j < c; ++j) o[j] = (xr[j] - mean[j]) * rstd[j] * gamma[j] + beta[j];
    }
  }
}

// Column sums of g and g xhat, and of d = g gamma and d xhat, in one pass over the rows.
constexpr long kColBlock = 256;  // columns per pass: four sums of them stay on the stack

void batch_norm_backward(const float* __restrict g, const float* __restrict xhat, long n, long c,
                         long ld, const float* __restrict gamma, const float* __restrict rstd,
                         bool batch_stats, float* __restrict dgamma, float* __restrict dbeta,
                         float* __restrict dx) {
  const float inv_n = 1.0f / static_cast<float>(n);
  for (long c0 = 0; c0 < c; c0 += kColBlock) {
    const long w = min_l(kColBlock, c - c0);
    float sg[kColBlock], sgx[kColBlock], s1[kColBlock], s2[kColBlock];
    for (long j = 0; j < w; ++j) sg[j] = sgx[j] = s1[j] = s2[j] = 0.0f;
    for (long r = 0; r < n; ++r) {
      const float* gr = g + r * ld + c0;
      const float* hr = xhat + r * ld + c0;
      for (long j = 0; j < w; ++j) {
        const float d = gr[j] * gamma[c0 + j];
        sg[j] += gr[j];
        sgx[j] += gr[j] * hr[j];
        s1[j] += d;
        s2[j] += d * hr[j];
      }
    }
    if (dgamma != nullptr)
      for (long j = 0; j < w; ++j) dgamma[c0 + j] = sgx[j];
    if (dbeta != nullptr)
      for (long j = 0; j < w; ++j) dbeta[c0 + j] = sg[j];
    if (dx == nullptr) continue;
    for (long j = 0; j < w; ++j) {
      s1[j] *= inv_n;
      s2[j] *= inv_n;
    }
    for (long r = 0; r < n; ++r) {
      const float* gr = g + r * ld + c0;
      const float* hr = xhat + r * ld + c0;
      float* d = dx + r * ld + c0;
      if (batch_stats) {
        for (long j = 0; j < w; ++j)
          d[j] = (gr[j] * gamma[c0 + j] - hr[j] * s2[j] - s1[j]) * rstd[c0 + j];
      } else {
        for (long j = 0; j < w; ++j) d[j] = gr[j] * gamma[c0 + j] * rstd[c0 + j];
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// LayerNorm: each row's sums in kW lanes (lane l takes the columns = l mod kW), then the lanes
// in order, then the columns past the last whole register.

HR_INLINE float hsum(vec v) {
  float s = 0.0f;
  for (int i = 0; i < kW; ++i) s += v[i];
  return s;
}

HR_INLINE float row_sum(const float* x, long c) {
  vec acc = vec{};
  long j = 0;
  for (; j + kW <= c; j += kW) acc += loadu(x + j);
  float s = hsum(acc);
  for (; j < c; ++j) s += x[j];
  return s;
}

void layer_norm_forward(const float* __restrict x, long rows, long c,
                        const float* __restrict gamma, const float* __restrict beta, float eps,
                        float* __restrict xhat, float* __restrict rstd, float* __restrict out) {
  const float inv_c = 1.0f / static_cast<float>(c);
  for (long r = 0; r < rows; ++r) {
    const float* xr = x + r * c;
    float* h = xhat + r * c;
    const float mu = row_sum(xr, c) * inv_c;
    for (long j = 0; j < c; ++j) h[j] = xr[j] - mu;
    vec acc = vec{};
    long j = 0;
    for (; j + kW <= c; j += kW) {
      const vec d = loadu(h + j);
      acc += d * d;
    }
    float ss = hsum(acc);
    for (; j < c; ++j) ss += h[j] * h[j];
    const float rs = 1.0f / __builtin_sqrtf(ss * inv_c + eps);
    rstd[r] = rs;
    float* o = out + r * c;
    for (long k = 0; k < c; ++k) {
      h[k] *= rs;
      o[k] = h[k] * gamma[k] + beta[k];
    }
  }
}

void layer_norm_backward(const float* __restrict g, const float* __restrict xhat,
                         const float* __restrict rstd, long rows, long c,
                         const float* __restrict gamma, float* __restrict dgamma,
                         float* __restrict dbeta, float* __restrict dx) {
  if (dgamma != nullptr || dbeta != nullptr) {
    if (dgamma != nullptr)
      for (long j = 0; j < c; ++j) dgamma[j] = 0.0f;
    if (dbeta != nullptr)
      for (long j = 0; j < c; ++j) dbeta[j] = 0.0f;
    for (long r = 0; r < rows; ++r) {
      const float* gr = g + r * c;
      const float* hr = xhat + r * c;
      if (dgamma != nullptr)
        for (long j = 0; j < c; ++j) dgamma[j] += gr[j] * hr[j];
      if (dbeta != nullptr)
        for (long j = 0; j < c; ++j) dbeta[j] += gr[j];
    }
  }
  if (dx == nullptr) return;
  const float inv_c = 1.0f / static_cast<float>(c);
  for (long r = 0; r < rows; ++r) {
    const float* gr = g + r * c;
    const float* hr = xhat + r * c;
    float* d = dx + r * c;
    for (long j = 0; j < c; ++j) d[j] = gr[j] * gamma[j];
    vec a1 = vec{}, a2 = vec{};
    long j = 0;
    for (; j + kW <= c; j += kW) {
      const vec dv = loadu(d + j);
      a1 += dv;
      a2 += dv * loadu(hr + j);
    }
    float m1 = hsum(a1), m2 = hsum(a2);
    for (; j < c; ++j) {
      m1 += d[j];
      m2 += d[j] * hr[j];
    }
    m1 *= inv_c;
    m2 *= inv_c;
    const float rs = rstd[r];
    for (long k = 0; k < c; ++k) d[k] = (d[k] - hr[k] * m2 - m1) * rs;
  }
}

// ---------------------------------------------------------------------------------------------
// Dropout masks (core/ops/dropout.cpp has the generator's rationale) and products.

void dropout_mask(float* __restrict mask, long b, long e, unsigned long long key,
                  unsigned long long threshold, unsigned keep_bits) {
  for (long i = b; i < e; ++i) {
    unsigned long long z = key + static_cast<unsigned long long>(i + 1) * 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    // All ones or all zeros, ANDed with keep_scale's bits: no branch on a random decision.
    const unsigned keep = 0u - static_cast<unsigned>((z >> 40) >= threshold);
    const unsigned bits = keep & keep_bits;
    __builtin_memcpy(mask + i, &bits, sizeof bits);
  }
}

void mul(const float* __restrict a, const float* __restrict b, float* __restrict out, long n) {
  for (long i = 0; i < n; ++i) out[i] = a[i] * b[i];
}

// ---------------------------------------------------------------------------------------------
// GELU in training. exp_v is Eigen 3.4's pexp_float (Cephes' polynomial), written out on this
// file's vectors like erf_v; floor and 2^m by integer conversion (|m| <= 128 after the clamp;
// 2^m as two factors so that m = -128 stays representable, as Eigen's pldexp does).

HR_INLINE vec exp_v(vec x0) {
  const vec hi = splat(88.723f), lo = splat(-88.723f);
  vec x = x0 < hi ? x0 : hi;
  x = x > lo ? x : lo;
  const vec t = x * 1.44269504088896341f + 0.5f;
  vec m = __builtin_convertvector(__builtin_convertvector(t, veci), vec);  // toward zero
  m = m > t ? m - 1.0f : m;                                                // floor
  vec r = m * -0.693359375f + x;
  r = m * 2.12194440e-4f + r;
  const vec r2 = r * r, r3 = r2 * r;
  vec y = r * 1.9875691500E-4f + 1.3981999507E-3f;
  vec y1 = r * 4.1665795894E-2f + 1.6666665459E-1f;
  const vec y2 = r + 1.0f;
  y = y * r + 8.3334519073E-3f;
  y1 = y1 * r + 5.0000001201E-1f;
  y = y * r3 + y1;
  y = y * r2 + y2;
  const veci mi = __builtin_convertvector(m, veci);
  const veci m1 = mi >> 1, m2 = mi - m1;  // arithmetic shift: floor(m / 2)
  const veci e1 = (m1 + 127) << 23, e2 = (m2 + 127) << 23;
  vec f1, f2;
  __builtin_memcpy(&f1, &e1, sizeof f1);
  __builtin_memcpy(&f2, &e2, sizeof f2);
  const vec res = y * f1 * f2;
  return res > x0 ? res : x0;
}

HR_INLINE vec gelu_v(vec x) {
  return 0.5f * x * (1.0f + erf_v(x * 0.70710678118654752f));
}

HR_INLINE vec gelu_grad_v(vec x, vec g) {
  const vec phi = 0.5f * (1.0f + erf_v(x * 0.70710678118654752f));
  return (phi + x * 0.39894228040143268f * exp_v(-0.5f * (x * x))) * g;
}

void gelu(const float* x, float* y, long n) {
  long i = 0;
  for (; i + kW <= n; i += kW) storeu(y + i, gelu_v(loadu(x + i)));
  if (i < n) {
    float t[kW] = {};
    for (long k = i; k < n; ++k) t[k - i] = x[k];
    const vec v = gelu_v(loadu(t));
    for (long k = i; k < n; ++k) y[k] = v[k - i];
  }
}

void gelu_backward(const float* x, const float* g, float* d, long n) {
  long i = 0;
  for (; i + kW <= n; i += kW) storeu(d + i, gelu_grad_v(loadu(x + i), loadu(g + i)));
  if (i < n) {
    float tx[kW] = {}, tg[kW] = {};
    for (long k = i; k < n; ++k) {
      tx[k - i] = x[k];
      tg[k - i] = g[k];
    }
    const vec v = gelu_grad_v(loadu(tx), loadu(tg));
    for (long k = i; k < n; ++k) d[k] = v[k - i];
  }
}

// ---------------------------------------------------------------------------------------------
// The loss and the bias gradient: column sums of [n, c] blocks, rows in order per column.

void column_sums(const float* __restrict g, long n, long c, long ld, float* __restrict out,
                 bool accumulate) {
  for (long c0 = 0; c0 < c; c0 += kColBlock) {
    const long w = min_l(kColBlock, c - c0);
    float s[kColBlock];
    for (long j = 0; j < w; ++j) s[j] = 0.0f;
    for (long r = 0; r < n; ++r) {
      const float* gr = g + r * ld + c0;
      for (long j = 0; j < w; ++j) s[j] += gr[j];
    }
    float* o = out + c0;
    if (accumulate) {
      for (long j = 0; j < w; ++j) o[j] += s[j];
    } else {
      for (long j = 0; j < w; ++j) o[j] = s[j];
    }
  }
}

double weighted_sq_diff(const float* __restrict pred, const float* __restrict target,
                        const float* __restrict w, long rows, long cols,
                        float* __restrict diff) {
  double total = 0.0;
  for (long c0 = 0; c0 < cols; c0 += kColBlock) {
    const long cw = min_l(kColBlock, cols - c0);
    double acc[kColBlock];
    for (long j = 0; j < cw; ++j) acc[j] = 0.0;
    for (long r = 0; r < rows; ++r) {
      const long o = r * cols + c0;
      for (long j = 0; j < cw; ++j) {
        const float d = pred[o + j] - target[o + j];
        diff[o + j] = d;
        // Weighted: the weighted square in float, as Eigen's expression did; plain: in double.
        acc[j] += w != nullptr ? static_cast<double>(d * d * w[c0 + j])
                               : static_cast<double>(d) * static_cast<double>(d);
      }
    }
    for (long j = 0; j < cw; ++j) total += acc[j];
  }
  return total;
}

void scale_columns(const float* __restrict x, const float* __restrict w, float s, long rows,
                   long cols, float* __restrict out) {
  for (long r = 0; r < rows; ++r) {
    const float* xr = x + r * cols;
    float* o = out + r * cols;
    if (w != nullptr) {
      for (long j = 0; j < cols; ++j) o[j] = xr[j] * w[j] * s;
    } else {
      for (long j = 0; j < cols; ++j) o[j] = xr[j] * s;
    }
  }
}

#if HANDRETARGET_KERNEL_VARIANT > 0
#define HR_GEMM gemm, gemm_work_floats
#else
#define HR_GEMM nullptr, nullptr
#endif
constexpr KernelTable kTable{kName,
                             HR_GEMM,
                             dense_rows,
                             fill_rows,
                             leaky_relu,
                             leaky_relu_backward,
                             adam,
                             column_mean_var,
                             batch_norm_apply,
                             batch_norm_backward,
                             layer_norm_forward,
                             layer_norm_backward,
                             dropout_mask,
                             mul,
                             gelu,
                             gelu_backward,
                             column_sums,
                             weighted_sq_diff,
                             scale_columns};
#undef HR_GEMM

}  // namespace

#if HANDRETARGET_KERNEL_VARIANT == 0
const KernelTable* kernels_baseline() { return &kTable; }
#elif HANDRETARGET_KERNEL_VARIANT == 1
const KernelTable* kernels_avx2() { return &kTable; }
#else
const KernelTable* kernels_avx512() { return &kTable; }
#endif

}  // namespace handretarget::cpu
