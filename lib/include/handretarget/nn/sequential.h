// Layers in a row: a Sequential's forward, lower_onnx and lower_plan walk its children in
// registration order, each child's ONNX nodes in a scope of its name, so a composite model states
// its structure once, as the list of its layers.
//
// A child is described before it is built (LayerSpec: its name, role, parameter count and how to
// build it), so the parameter count of a whole list is known without allocating anything; the
// model registry checks it against the budget (models/model.h) before building.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "handretarget/nn/layer.h"

namespace handretarget {

class Sequential : public Layer {
 public:
  // Builds every spec in order and registers it under its name and role.
  explicit Sequential(std::vector<LayerSpec> specs);
  // A spec of a Sequential of these children.
  static LayerSpec spec(std::string name, std::vector<LayerSpec> children, ModuleRole role = ModuleRole::kBody);

  Tensor forward(const Tensor& x) override;
  OnnxValue lower_onnx(const OnnxValue& x) const override;
  PlanValue lower_plan(PlanBuilder& b, const PlanValue& x) const override;

  std::size_t size() const { return layers_.size(); }
  const Layer& at(std::size_t i) const { return *layers_.at(i); }
  const std::string& name_at(std::size_t i) const { return names_.at(i); }
  // Child i as the layer type it was built as; std::bad_cast for another type.
  template <typename L>
  const L& get(std::size_t i) const {
    return dynamic_cast<const L&>(at(i));
  }

 private:
  std::vector<std::string> names_;
  std::vector<std::unique_ptr<Layer>> layers_;
};

}  // namespace handretarget
