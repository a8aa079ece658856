// Layer: a module with one input and one output in each of its three forms (forward, ONNX,
// inference plan), which a Sequential (nn/sequential.h) can hold; LayerSpec: a layer described
// before it is built, with its parameter count, so a model's size is known without allocating.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "handretarget/nn/module.h"

namespace handretarget {

// A module with one input and one output in each of the three forms.
class Layer : public Module {
 public:
  // x:[n, in] -> [n, out]
  virtual Tensor forward(const Tensor& x) = 0;
  // Eval mode as ONNX nodes.
  virtual OnnxValue lower_onnx(const OnnxValue& x) const = 0;
  // Eval mode as inference-plan steps.
  virtual PlanValue lower_plan(PlanBuilder& b, const PlanValue& x) const = 0;
};

// A child before it is built. make draws its initial parameters (from the generator the spec
// was made with), so specs are built in order, once.
struct LayerSpec {
  std::string name;
  double parameters = 0;  // what make's layer will hold; a double, as the budget check counts
  std::function<std::unique_ptr<Layer>()> make;
  ModuleRole role = ModuleRole::kBody;
};

// The parameters of the layers the specs describe, summed.
double parameter_count(const std::vector<LayerSpec>& specs);

}  // namespace handretarget
