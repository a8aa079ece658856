// Modules: named parameters, buffers and submodules, PyTorch style.
//
// A module registers its parameters ("weight"), buffers (running statistics: state that is
// saved but not trained) and child modules ("fc1") by name; named_parameters() returns keys
// such as "encoder.layers.0.attn.wq". Children are owned by the parent as members; the registry
// holds non-owning pointers, so modules are neither copyable nor movable.
//
// Lowering: beside its forward, a module offers its eval-mode computation twice more, from the
// same parameters: lower_onnx(x) as ONNX nodes (core/onnx_graph.h) and lower_plan(b, x) as steps
// of an inference plan (core/inference_plan.h); x is the value of its input, the result that of
// its output.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "handretarget/core/inference_plan.h"
#include "handretarget/core/onnx_graph.h"
#include "handretarget/core/tensor.h"

namespace handretarget {

class Module {
 public:
  Module() = default;
  virtual ~Module() = default;
  Module(const Module&) = delete;
  Module& operator=(const Module&) = delete;

  std::vector<std::pair<std::string, Tensor>> named_parameters() const;
  std::vector<Tensor> parameters() const;
  // Buffers are plain matrices (e.g. BatchNorm running mean); they are saved and loaded.
  std::vector<std::pair<std::string, Matrix*>> named_buffers();
  // Parameters then buffers, as a checkpoint sees them.
  std::vector<std::pair<std::string, Matrix*>> named_state();
  std::size_t parameter_count() const;

  // Switches this module and every descendant between training and evaluation behaviour.
  void train(bool on = true);
  void eval() { train(false); }
  bool is_training() const { return training_; }

  void zero_grad() const;

 protected:
  Tensor& register_parameter(std::string name, Tensor t);
  Matrix& register_buffer(std::string name, Matrix* m);
  template <typename M>
  M& register_module(std::string name, M& m) {
    children_.emplace_back(std::move(name), &m);
    return m;
  }

 private:
  void collect_parameters(const std::string& prefix,
                          std::vector<std::pair<std::string, Tensor>>& out) const;
  void collect_buffers(const std::string& prefix,
                       std::vector<std::pair<std::string, Matrix*>>& out);

  bool training_ = true;
  std::vector<std::pair<std::string, Tensor>> params_;
  std::vector<std::pair<std::string, Matrix*>> buffers_;
  std::vector<std::pair<std::string, Module*>> children_;
};

}  // namespace handretarget
