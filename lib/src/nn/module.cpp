#include "handretarget/nn/module.h"

namespace handretarget {

namespace {
// The prefix of a child's keys: "" for a transparent child.
std::string child_prefix(const std::string& prefix, const std::string& name) {
  return name.empty() ? prefix : prefix + name + ".";
}
}  // namespace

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
  for (const Child& c : children_) c.module->collect_parameters(child_prefix(prefix, c.name), out);
}

void Module::collect_head_parameters(const std::string& prefix,
                                     std::vector<std::pair<std::string, Tensor>>& out) const {
  for (const Child& c : children_) {
    if (c.role == ModuleRole::kHead) {
      c.module->collect_parameters(child_prefix(prefix, c.name), out);
    } else {
      c.module->collect_head_parameters(child_prefix(prefix, c.name), out);
    }
  }
}

std::vector<std::pair<std::string, Tensor>> Module::named_head_parameters() const {
  std::vector<std::pair<std::string, Tensor>> out;
  collect_head_parameters("", out);
  return out;
}

void Module::check_values(const std::string& path) const {
  for (const Child& c : children_) c.module->check_values(child_path(path, c.name));
}

void Module::collect_buffers(const std::string& prefix,
                             std::vector<std::pair<std::string, Matrix*>>& out) {
  for (const auto& [name, m] : buffers_) out.emplace_back(prefix + name, m);
  for (const Child& c : children_) c.module->collect_buffers(child_prefix(prefix, c.name), out);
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
  for (const Child& c : children_) c.module->train(on);
}

void Module::zero_grad() const {
  for (const auto& [name, t] : named_parameters()) t.zero_grad();
}

}  // namespace handretarget
