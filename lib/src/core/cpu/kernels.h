// The table of hot kernels that runtime CPU dispatch selects from (private to lib/src).
//
// kernels_variant.cpp is compiled once per instruction set (baseline x86-64, x86-64-v3 with AVX2
// and FMA, x86-64-v4 with AVX-512) and each copy fills one KernelTable; cpu_dispatch.cpp picks a
// table at start-up. The boundary is plain pointers and sizes: no Eigen type, no std template and
// no inline function of a shared header is instantiated in a variant object, because such an
// instantiation has the same mangled name in every variant and the linker would keep one of them
// arbitrarily (an AVX-512 copy could then run on a CPU without it). tests/core/variant_symbols
// checks each variant object's exported symbols.
#pragma once

namespace handretarget::cpu {

// The activation fused into a dense kernel's store (LeakyReLU(slope) or exact GELU with Eigen's
// float erf approximation).
enum class KernelAct : int { none = 0, leaky_relu = 1, gelu = 2 };

struct KernelTable {
  const char* name;  // "baseline", "avx2", "avx512"

  // C[m,n] = (accumulate ? C : 0) + op(A) op(B), all row-major; op(A) is [m,k]: A[i*lda + p], or
  // A[p*lda + i] when trans_a; op(B) is [k,n]: B[p*ldb + j], or B[j*ldb + p] when trans_b.
  // work: at least gemm_work_floats(m, n, k) floats, 64-byte aligned. Deterministic: the
  // summation order depends on k only. nullptr in the baseline table: dispatch.cpp then runs
  // Eigen's product, compiled with the build's own flags (SSE2 in the default build).
  void (*gemm)(bool trans_a, bool trans_b, long m, long n, long k, const float* a, long lda,
               const float* b, long ldb, float* c, long ldc, bool accumulate, float* work);
  long (*gemm_work_floats)(long m, long n, long k);

  // The inference plans' packed dense layer (core/inference_matvec.h has the layout): for each
  // of rows rows t, y_t = act(W x_t + bias [+ res_t]); w is panels of 16 outputs (in x 16 floats
  // each), bias panels * 16 floats; res may be nullptr.
  void (*dense_rows)(const float* w, const float* bias, long in, long out, const float* x,
                     long rows, long xs, float* y, long ys, const float* res, long rs,
                     KernelAct act, float slope);

  // The elementwise passes around linear_leaky_relu's products (strided [rows, cols] blocks):
  // c = broadcast row; c = c > 0 ? c : slope c in place; d = out > 0 ? g : slope g (backward).
  void (*fill_rows)(float* c, long rows, long cols, long ldc, const float* row);
  void (*leaky_relu)(float* c, long rows, long cols, long ldc, float slope);
  void (*leaky_relu_backward)(const float* out, const float* g, float* d, long n, float slope);

  // Adam (torch's formula with L2 weight decay) on n elements: g' = g + wd w;
  // m = b1 m + (1 - b1) g'; v = b2 v + (1 - b2) g'^2; w -= step_size m / (sqrt(v) inv_sqrt_bc2 + eps).
  void (*adam)(float* w, float* m, float* v, const float* g, long n, float b1, float b2,
               float wd, float step_size, float inv_sqrt_bc2, float eps);

  // BatchNorm1d on the columns of an [n, c] block with row stride ld (the caller splits the
  // columns over threads). column_mean_var: per column the mean and the biased variance (two
  // passes, each summed over the rows in order). batch_norm_apply: xhat = (x - mean) rstd,
  // out = xhat gamma + beta (xhat may be nullptr: eval). batch_norm_backward: dgamma =
  // colsum(g xhat), dbeta = colsum(g) (either may be nullptr), and dx (nullptr: none) = rstd
  // (d - xhat colmean(d xhat) - colmean(d)) with d = g gamma when batch_stats, else rstd d.
  void (*column_mean_var)(const float* x, long n, long c, long ld, float* mean, float* var);
  void (*batch_norm_apply)(const float* x, long n, long c, long ld, const float* mean,
                           const float* rstd, const float* gamma, const float* beta, float* xhat,
                           float* out);
  void (*batch_norm_backward)(const float* g, const float* xhat, long n, long c, long ld,
                              const float* gamma, const float* rstd, bool batch_stats,
                              float* dgamma, float* dbeta, float* dx);

  // LayerNorm over each of rows contiguous rows of c floats: xhat = (x - mean) rstd with rstd =
  // 1 / sqrt(biased var + eps), out = xhat gamma + beta; backward: dgamma = colsum(g xhat),
  // dbeta = colsum(g) (either may be nullptr), dx = rstd (d - mean(d) - xhat mean(d xhat)) with
  // d = g gamma (nullptr: none).
  void (*layer_norm_forward)(const float* x, long rows, long c, const float* gamma,
                             const float* beta, float eps, float* xhat, float* rstd, float* out);
  void (*layer_norm_backward)(const float* g, const float* xhat, const float* rstd, long rows,
                              long c, const float* gamma, float* dgamma, float* dbeta, float* dx);

  // Entries [b, e) of a dropout mask: entry i keeps (bits keep_bits, i.e. 1 / (1 - p)) when the
  // top 24 bits of SplitMix64's output for (key, i) are >= threshold, else 0 (core/ops/dropout.cpp).
  // Integer arithmetic only: every variant writes the same mask.
  void (*dropout_mask)(float* mask, long b, long e, unsigned long long key,
                       unsigned long long threshold, unsigned keep_bits);
  // out[i] = a[i] * b[i].
  void (*mul)(const float* a, const float* b, float* out, long n);
  // Exact GELU with Eigen's float erf, y = x Phi(x); backward d = (Phi(x) + x phi(x)) g with
  // Eigen's float exp.
  void (*gelu)(const float* x, float* y, long n);
  void (*gelu_backward)(const float* x, const float* g, float* d, long n);

  // out[j] (+)= sum over the n rows of g[r ld + j] (a bias gradient).
  void (*column_sums)(const float* g, long n, long c, long ld, float* out, bool accumulate);
  // The squared-error loss over contiguous [rows, cols]: diff = pred - target, and returns the
  // sum of diff^2 w[j] (w nullptr: weights 1), accumulated in double (per column over the rows,
  // then the columns in order). scale_columns: out = x w[j] s (w nullptr: x s), the gradient.
  double (*weighted_sq_diff)(const float* pred, const float* target, const float* w, long rows,
                             long cols, float* diff);
  void (*scale_columns)(const float* x, const float* w, float s, long rows, long cols, float* out);
};

// One per compiled variant (kernels_variant.cpp); nullptr from the ones not built for this target.
const KernelTable* kernels_baseline();
const KernelTable* kernels_avx2();
const KernelTable* kernels_avx512();

}  // namespace handretarget::cpu
