// Central-difference gradient check for a whole module: every named parameter, plus any extra
// leaf tensors (e.g. the input), through a forward closure.
//
// Same scheme and tolerances as support/gradcheck.h: L = sum(W .* f()), W fixed random weights,
// analytic gradients from f().backward(W), numeric ones from perturbing each entry in place by
// the float-representable step around h. The closure must be deterministic (eval mode, or
// dropout 0), because it is evaluated twice per entry.
#pragma once

#include <functional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>

#include "handretarget/nn/module.h"
#include "support/gradcheck.h"

namespace handretarget::testing {

inline void check_module_gradients(const Module& module, const std::function<Tensor()>& f,
                                   const std::vector<std::pair<std::string, Tensor>>& extra = {},
                                   const GradcheckOptions& opt = {}) {
  std::vector<std::pair<std::string, Tensor>> leaves = module.named_parameters();
  for (const auto& e : extra) {
    e.second.set_requires_grad(true);
    leaves.push_back(e);
  }
  for (auto& [name, t] : leaves) t.zero_grad();
  Rng rng(opt.seed);
  Tensor out = f();
  const Matrix w = random_matrix(out.rows(), out.cols(), rng, 0.5, 1.5);
  out.backward(w);
  for (auto& [name, t] : leaves) {
    const Matrix analytic = t.grad();
    Matrix& value = t.mutable_value();
    int failures = 0;
    for (Index i = 0; i < value.size(); ++i) {
      const float x0 = value.data()[i];
      auto eval_at = [&](float x) {
        value.data()[i] = x;
        NoGradGuard guard;
        const double s = weighted_sum(f().value(), w);
        value.data()[i] = x0;
        return s;
      };
      const float up = static_cast<float>(double(x0) + opt.h);
      const float dn = static_cast<float>(double(x0) - opt.h);
      const double numeric = (eval_at(up) - eval_at(dn)) / (double(up) - double(dn));
      const double a = analytic.data()[i];
      if (std::abs(a - numeric) > opt.atol + opt.rtol * std::abs(numeric)) {
        if (++failures <= 5) {
          std::ostringstream msg;
          msg << name << " entry " << i << ": analytic " << a << " numeric " << numeric;
          FAIL_CHECK(msg.str());
        }
      }
    }
    CHECK(failures == 0);
  }
}

}  // namespace handretarget::testing
