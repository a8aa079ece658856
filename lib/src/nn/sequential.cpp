#include "handretarget/nn/sequential.h"

#include <utility>

namespace handretarget {

double parameter_count(const std::vector<LayerSpec>& specs) {
  double n = 0;
  for (const LayerSpec& s : specs) n += s.parameters;
  return n;
}

Sequential::Sequential(std::vector<LayerSpec> specs) {
  for (LayerSpec& s : specs) {
    layers_.push_back(s.make());
    names_.push_back(s.name);
    register_module(std::move(s.name), *layers_.back(), s.role);
  }
}

LayerSpec Sequential::spec(std::string name, std::vector<LayerSpec> children, ModuleRole role) {
  const double n = handretarget::parameter_count(children);
  // shared: std::function needs a copyable callable; the specs are built once, by the one make.
  auto held = std::make_shared<std::vector<LayerSpec>>(std::move(children));
  return {std::move(name), n, [held] { return std::make_unique<Sequential>(std::move(*held)); }, role};
}

Tensor Sequential::forward(const Tensor& x) {
  Tensor h = x;
  for (auto& layer : layers_) h = layer->forward(h);
  return h;
}

OnnxValue Sequential::lower_onnx(const OnnxValue& x) const {
  OnnxGraph& g = x.graph();
  OnnxValue h = x;
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    OnnxGraph::Scope s(g, names_[i]);
    h = layers_[i]->lower_onnx(h);
  }
  return h;
}

PlanValue Sequential::lower_plan(PlanBuilder& b, const PlanValue& x) const {
  PlanValue h = x;
  for (const auto& layer : layers_) h = layer->lower_plan(b, h);
  return h;
}

}  // namespace handretarget
