#include "handretarget/nn/batch_norm.h"

#include <cmath>
#include <vector>

#include "handretarget/core/errors.h"
#include "handretarget/core/json_reader.h"
#include "handretarget/core/ops/norm.h"

namespace handretarget {

BatchNorm1d::BatchNorm1d(const BatchNormOptions& options)
    : options_(options),
      running_mean_(Matrix::Zero(1, options.features)),
      running_var_(Matrix::Ones(1, options.features)) {
  weight_ = register_parameter("weight", Tensor::constant(1, options.features, 1.0f));
  bias_ = register_parameter("bias", Tensor::zeros(1, options.features));
  register_buffer("running_mean", &running_mean_);
  register_buffer("running_var", &running_var_);
}

LayerSpec BatchNorm1d::spec(std::string name, const BatchNormOptions& options) {
  return {std::move(name), parameter_count(options), [options] { return std::make_unique<BatchNorm1d>(options); }};
}

Tensor BatchNorm1d::forward(const Tensor& x) {
  return batch_norm(x, weight_, bias_, running_mean_, running_var_, is_training(),
                    options_.momentum, options_.eps);
}

void BatchNorm1d::check_values(const std::string& path) const {
  // eps is fixed at construction today, not read from a file; this guards the day it becomes an
  // option.
  if (!(std::isfinite(options_.eps) && options_.eps > 0.0f)) {
    throw ParseError("BatchNorm " + path + " has eps " + format_float(options_.eps) + "; it must be finite and > 0");
  }
  for (Index c = 0; c < running_var_.size(); ++c) {
    const float v = running_var_.data()[c];
    if (!(v >= 0.0f)) {
      throw ParseError("tensor '" + child_path(path, "running_var") + "' holds " + format_float(v) + " at index " +
                       std::to_string(c) + ": a BatchNorm running variance must be >= 0");
    }
  }
  Module::check_values(path);
}

OnnxValue BatchNorm1d::lower_onnx(const OnnxValue& x) const {
  std::vector<float> s(static_cast<std::size_t>(options_.features)), t(s.size());
  for (Index i = 0; i < options_.features; ++i) {
    // In float, as core/ops/norm.cpp's eval path and the inference plan compute it.
    const float rstd = 1.0f / std::sqrt(running_var_(0, i) + options_.eps);
    s[static_cast<std::size_t>(i)] = weight_.value()(0, i) * rstd;
    t[static_cast<std::size_t>(i)] = bias_.value()(0, i) - running_mean_(0, i) * s[static_cast<std::size_t>(i)];
  }
  OnnxGraph& g = x.graph();
  return x * g.add_floats("scale", {options_.features}, std::move(s)) +
         g.add_floats("shift", {options_.features}, std::move(t));
}

PlanValue BatchNorm1d::lower_plan(PlanBuilder& b, const PlanValue& x) const {
  // Eigen's rsqrt here (not lower_onnx's 1 / sqrt): the hand-written FCNN plan computed it so,
  // and the lowered plan keeps its bits.
  const Eigen::ArrayXf rstd = (running_var_.row(0).transpose().array() + options_.eps).rsqrt();
  Eigen::VectorXf s = (weight_.value().row(0).transpose().array() * rstd).matrix();
  Eigen::VectorXf t =
      (bias_.value().row(0).transpose().array() - running_mean_.row(0).transpose().array() * s.array())
          .matrix();
  return b.affine(x, std::move(s), std::move(t));
}

}  // namespace handretarget
