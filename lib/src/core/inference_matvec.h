// Packed dense layers for single-sample inference: the dense steps of core/inference_plan.h
// (private to lib/src; the tests include it to check every kernel against a plain reference).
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
// The kernel itself is core/cpu/kernels_variant.cpp's dense_rows, compiled for baseline x86-64,
// AVX2 + FMA and AVX-512 and chosen at start-up (handretarget/core/cpu.h); this header keeps the
// layout and hands the kernel plain pointers. Results depend on the variant only through float
// rounding (FMA); a given variant is deterministic (fixed summation order, no threads). Nothing
// here allocates after construction.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/cpu/dispatch.h"
#include "handretarget/core/tensor.h"

namespace handretarget::inference {

inline constexpr Index kPanel = 16;

// The activation applied to the 16 sums before the store: LeakyReLU with a slope (PyTorch's
// select x > 0 ? x : slope * x), or exact GELU 0.5 x (1 + erf(x / sqrt 2)) with Eigen's float erf
// approximation, the formula of core/ops/activation.cpp. Fusing GELU here lets its arithmetic
// overlap the loads of the next panel instead of running as a separate pass after the layer.
enum class Act { none, leaky_relu, gelu };

// W [out, in] and b [out] in panel layout (see the top of this file).
static_assert(static_cast<int>(Act::leaky_relu) == static_cast<int>(cpu::KernelAct::leaky_relu) &&
              static_cast<int>(Act::gelu) == static_cast<int>(cpu::KernelAct::gelu));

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
    // Start on a 64-byte boundary ourselves: Eigen aligns to 16 bytes only in a build for
    // baseline x86-64, and an AVX-512 kernel's panel loads would then straddle cache lines.
    buf_.resize(total + kPanel);
    const auto misaligned = reinterpret_cast<std::uintptr_t>(buf_.data()) % 64;
    float* base = buf_.data() + (misaligned == 0 ? 0 : (64 - misaligned) / sizeof(float));
    Index at = 0;
    for (PackedDense* l : layers) {
      const Index n = l->weight_floats();  // a multiple of 16: panels stay 64-byte aligned
      std::copy(l->weights(), l->weights() + n, base + at);
      l->w.resize(0);
      l->arena_w = base + at;
      at += n;
    }
  }

 private:
  Eigen::VectorXf buf_;
};

// For each of rows rows t: y_t = act(W x_t + b [+ res_t]), x_t = x + t*xs (d.in floats),
// y_t = y + t*ys and res_t = res + t*rs (d.out floats each; res may be nullptr). y must not
// overlap x; it may be res only if ys == rs (each output is read before it is written).
// kt: the kernel table to run (the active variant's unless a test compares variants).
inline void dense_rows(const cpu::KernelTable& kt, const PackedDense& d, const float* x,
                       Index rows, Index xs, float* y, Index ys, const float* res = nullptr,
                       Index rs = 0, Act act = Act::none, float slope = 0.0f) {
  kt.dense_rows(d.weights(), d.b.data(), d.in, d.out, x, rows, xs, y, ys, res, rs,
                static_cast<cpu::KernelAct>(act), slope);
}
inline void dense_rows(const PackedDense& d, const float* x, Index rows, Index xs, float* y,
                       Index ys, const float* res = nullptr, Index rs = 0, Act act = Act::none,
                       float slope = 0.0f) {
  dense_rows(cpu::kernels(), d, x, rows, xs, y, ys, res, rs, act, slope);
}

// One row.
inline void dense(const PackedDense& d, const float* x, float* y, const float* res = nullptr,
                  Act act = Act::none, float slope = 0.0f) {
  dense_rows(d, x, 1, d.in, y, d.out, res, d.out, act, slope);
}

}  // namespace handretarget::inference
