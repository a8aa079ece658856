// Central-difference gradient check for ops and modules of the float32 core.
//
// For f: inputs -> out, take a fixed random weight W of out's shape and the scalar
// L = sum(W .* f(x)), summed in double. The analytic gradient is out.backward(W); the numeric
// one is (L(x + h e_i) - L(x - h e_i)) / 2h for every entry i of every input.
//
// Tolerances: float32 rounding of each output is ~6e-8 relative, so the numeric difference
// carries noise of about sqrt(numel) * 1e-7 / (2h); with h = 3e-3 and outputs of O(1) that is
// ~1e-4 for the sizes used in tests, and the O(h^2) truncation error is ~1e-5. We therefore
// accept |analytic - numeric| <= atol + rtol * |numeric| with atol = 2e-3, rtol = 1e-2 by default.
// Inputs are drawn away from kinks by the caller.
#pragma once

#include <cmath>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "handretarget/core/random.h"
#include "handretarget/core/tensor.h"

namespace handretarget::testing {

struct GradcheckOptions {
  double h = 3e-3;
  double atol = 2e-3;
  double rtol = 1e-2;
  // Inputs whose gradient is not checked (e.g. targets, indices); they still get no grad.
  std::vector<bool> skip;
  std::uint64_t seed = 1234;
};

using OpFn = std::function<Tensor(const std::vector<Tensor>&)>;

inline Matrix random_matrix(Index r, Index c, Rng& rng, double lo = -1.0, double hi = 1.0) {
  Matrix m(r, c);
  for (Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(rng.uniform(lo, hi));
  return m;
}

inline double weighted_sum(const Matrix& out, const Matrix& w) {
  double s = 0.0;
  for (Index i = 0; i < out.size(); ++i) s += double(out.data()[i]) * double(w.data()[i]);
  return s;
}

// Returns the worst violation ratio (<= 1 passes) and reports every failing entry via Catch.
inline void check_gradients(const OpFn& f, const std::vector<Matrix>& values,
                            const GradcheckOptions& opt = {}) {
  Rng rng(opt.seed);
  std::vector<Tensor> inputs;
  for (std::size_t k = 0; k < values.size(); ++k) {
    const bool skip = k < opt.skip.size() && opt.skip[k];
    inputs.emplace_back(values[k], !skip);
  }
  Tensor out = f(inputs);
  const Matrix w = random_matrix(out.rows(), out.cols(), rng, 0.5, 1.5);
  out.backward(w);

  for (std::size_t k = 0; k < values.size(); ++k) {
    if (k < opt.skip.size() && opt.skip[k]) continue;
    const Matrix analytic = inputs[k].grad();
    int failures = 0;
    for (Index i = 0; i < values[k].size(); ++i) {
      auto eval_at = [&](double delta) {
        std::vector<Tensor> shifted;
        for (std::size_t j = 0; j < values.size(); ++j) {
          Matrix v = values[j];
          if (j == k) v.data()[i] = static_cast<float>(double(v.data()[i]) + delta);
          shifted.emplace_back(std::move(v), false);
        }
        NoGradGuard guard;
        return weighted_sum(f(shifted).value(), w);
      };
      // Use the perturbation actually representable in float, not the nominal h.
      const float x0 = values[k].data()[i];
      const double up = double(static_cast<float>(double(x0) + opt.h)) - double(x0);
      const double dn = double(x0) - double(static_cast<float>(double(x0) - opt.h));
      const double numeric = (eval_at(up) - eval_at(-dn)) / (up + dn);
      const double a = analytic.data()[i];
      if (std::abs(a - numeric) > opt.atol + opt.rtol * std::abs(numeric)) {
        if (++failures <= 5) {
          std::ostringstream msg;
          msg << "input " << k << " entry " << i << ": analytic " << a << " numeric " << numeric;
          FAIL_CHECK(msg.str());
        }
      }
    }
    CHECK(failures == 0);
  }
}

}  // namespace handretarget::testing
