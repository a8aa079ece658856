#include "handretarget/nn/module.h"

namespace handretarget {

Tensor& Module::register_parameter(std::string name, Tensor t) {
  t.set_requires_grad(true);
  params_.emplace_back(std::move(name), std::move(t));
  return params_.back().second;
}

Matrix& Module::register_buffer(std::string name, Matrix* m) {
  buffers_.emplace_back(std::move(name), m);
  return *m;
}

void Module::collect_parameters(const std::string& prefix,
                                std::vector<std::pair<std::string, Tensor>>& out) const {
  for (const auto& [name, t] : params_) out.emplace_back(prefix + name, t);
  for (const auto& [name, child] : children_) child->collect_parameters(prefix + name + ".", out);
}

void Module::collect_buffers(const std::string& prefix,
                             std::vector<std::pair<std::string, Matrix*>>& out) {
  for (const auto& [name, m] : buffers_) out.emplace_back(prefix + name, m);
  for (const auto& [name, child] : children_) child->collect_buffers(prefix + name + ".", out);
}

std::vector<std::pair<std::string, Tensor>> Module::named_parameters() const {
  std::vector<std::pair<std::string, Tensor>> out;
  collect_parameters("", out);
  return out;
}

std::vector<Tensor> Module::parameters() const {
  std::vector<Tensor> out;
  for (auto& [name, t] : named_parameters()) out.push_back(t);
  return out;
}

std::vector<std::pair<std::string, Matrix*>> Module::named_buffers() {
  std::vector<std::pair<std::string, Matrix*>> out;
  collect_buffers("", out);
  return out;
}

std::vector<std::pair<std::string, Matrix*>> Module::named_state() {
  std::vector<std::pair<std::string, Matrix*>> out;
  for (auto& [name, t] : named_parameters()) out.emplace_back(name, &t.mutable_value());
  for (auto& b : named_buffers()) out.push_back(b);
  return out;
}

std::size_t Module::parameter_count() const {
  std::size_t n = 0;
  for (const auto& [name, t] : named_parameters()) n += static_cast<std::size_t>(t.shape().numel());
  return n;
}

void Module::train(bool on) {
  training_ = on;
  for (auto& [name, child] : children_) child->train(on);
}

void Module::zero_grad() const {
  for (const auto& [name, t] : named_parameters()) t.zero_grad();
}

}  // namespace handretarget
