#include "handretarget/train/finetune_safety.h"

#include <cmath>
#include <string>

#include "handretarget/core/errors.h"

namespace handretarget {

Eigen::MatrixXd spread_glove_inputs(long n, int per_frame, int context, std::uint64_t seed) {
  if (n < 1 || per_frame < 1 || context < 1) {
    throw ConfigError("spread_glove_inputs: rows, inputs per frame and context must be at least 1");
  }
  Rng rng(seed);
  Eigen::MatrixXd x(n, static_cast<Index>(per_frame) * context);
  for (long i = 0; i < n; ++i) {
    for (int k = 0; k < per_frame; ++k) {
      const double v = rng.uniform();
      for (int t = 0; t < context; ++t) x(i, static_cast<Index>(t) * per_frame + k) = v;
    }
  }
  return x;
}

RehearsalMix::RehearsalMix(Matrix x, Matrix y, double ratio, std::uint64_t seed)
    : x_(std::move(x)), y_(std::move(y)), ratio_(ratio), rng_(seed) {
  if (x_.rows() == 0) throw ConfigError("rehearsal: the pool of rehearsal rows is empty");
  if (x_.rows() != y_.rows()) {
    throw ConfigError("rehearsal: " + std::to_string(x_.rows()) + " pool inputs but " + std::to_string(y_.rows()) +
                      " pool targets");
  }
  if (!(ratio >= 0.0 && ratio <= 100.0)) throw ConfigError("rehearsal: the ratio must be in [0, 100]");
}

Index RehearsalMix::rows_for(Index b) const {
  return static_cast<Index>(std::ceil(static_cast<double>(b) * ratio_ - 1e-9));
}

void RehearsalMix::extend(Matrix& x, Matrix& y) {
  const Index b = x.rows();
  const Index k = rows_for(b);
  if (k == 0) return;
  if (x.cols() != x_.cols() || y.cols() != y_.cols() || y.rows() != b) {
    throw ShapeError("rehearsal: a batch of [" + std::to_string(b) + ", " + std::to_string(x.cols()) + "] inputs and [" +
                     std::to_string(y.rows()) + ", " + std::to_string(y.cols()) + "] targets does not match the pool's " +
                     std::to_string(x_.cols()) + " and " + std::to_string(y_.cols()) + " columns");
  }
  xb_.resize(b + k, x.cols());
  yb_.resize(b + k, y.cols());
  xb_.topRows(b) = x;
  yb_.topRows(b) = y;
  for (Index i = 0; i < k; ++i) {
    const auto r = static_cast<Index>(rng_.below(static_cast<std::uint64_t>(x_.rows())));
    xb_.row(b + i) = x_.row(r);
    yb_.row(b + i) = y_.row(r);
  }
  x.swap(xb_);
  y.swap(yb_);
}

L2SpPenalty::L2SpPenalty(std::vector<Tensor> params, double alpha)
    : params_(std::move(params)), alpha_(static_cast<float>(alpha)) {
  if (!(alpha >= 0.0 && std::isfinite(alpha))) throw ConfigError("L2-SP: the strength must be a finite number >= 0");
  for (const auto& p : params_) base_.push_back(p.value());
}

double L2SpPenalty::value() const {
  double s = 0.0;
  for (std::size_t i = 0; i < params_.size(); ++i) {
    s += static_cast<double>((params_[i].value() - base_[i]).squaredNorm());
  }
  return static_cast<double>(alpha_) * s;
}

void L2SpPenalty::add_gradient() const {
  if (alpha_ == 0.0f) return;
  for (std::size_t i = 0; i < params_.size(); ++i) {
    params_[i].accumulate_grad((2.0f * alpha_) * (params_[i].value() - base_[i]));
  }
}

FrozenStatistics::FrozenStatistics(Module& module) {
  for (auto& [name, value] : module.named_buffers()) {
    slots_.push_back(value);
    values_.push_back(*value);
  }
}

void FrozenStatistics::restore() const {
  for (std::size_t i = 0; i < slots_.size(); ++i) *slots_[i] = values_[i];
}

GuardChoice guard_blend(const std::vector<Matrix*>& state, const std::vector<Matrix>& base,
                        const std::vector<Matrix>& tuned, const std::vector<double>& weights, double min_gain,
                        double base_loss, const std::function<double()>& loss) {
  if (!(min_gain >= 0.0 && min_gain < 1.0)) throw ConfigError("guard: the minimum gain must be in [0, 1)");
  if (state.size() != base.size() || state.size() != tuned.size()) {
    throw ConfigError("guard: " + std::to_string(state.size()) + " state entries, " + std::to_string(base.size()) +
                      " base and " + std::to_string(tuned.size()) + " tuned values");
  }
  for (double w : weights) {
    if (!(w > 0.0 && w <= 1.0)) throw ConfigError("guard: every blend weight must be in (0, 1]");
  }
  const auto set = [&](double w) {
    for (std::size_t i = 0; i < state.size(); ++i) {
      if (w == 0.0) {
        *state[i] = base[i];
      } else if (w == 1.0) {
        *state[i] = tuned[i];
      } else {
        *state[i] = base[i] + static_cast<float>(w) * (tuned[i] - base[i]);
      }
    }
  };
  GuardChoice c;
  c.loss = base_loss;
  double best = base_loss, best_w = 0.0;
  for (double w : weights) {
    set(w);
    const double l = loss();
    c.losses.push_back(l);
    if (l < best) {
      best = l;
      best_w = w;
    }
  }
  if (best_w > 0.0 && best < (1.0 - min_gain) * base_loss) {
    c.weight = best_w;
    c.loss = best;
  }
  set(c.weight);
  return c;
}

}  // namespace handretarget
