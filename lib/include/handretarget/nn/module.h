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
//
// Roles: a parent registers a child as a head (ModuleRole::kHead) when it maps the network's
// features to its outputs; named_head_parameters() collects those, whatever they are named (what
// fine-tuning trains with --freeze heads-only).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "handretarget/core/inference_plan.h"
#include "handretarget/core/onnx_graph.h"
#include "handretarget/core/tensor.h"

namespace handretarget {

// What a child module is to its parent: part of the body, or an output head.
enum class ModuleRole { kBody, kHead };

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
  // The parameters of every descendant registered as a head (and of the heads' own children),
  // with their full names, in registration order. Empty for a module without heads.
  std::vector<std::pair<std::string, Tensor>> named_head_parameters() const;

  // Checks loaded values (e.g. a model file's) that would make the eval forward non-finite for
  // every input: ParseError naming the module by path (its name in the model, "bn0",
  // "encoder.layers.1.norm2") and the value. This default checks every child under its name; a
  // module with such values (BatchNorm1d, LayerNorm) checks its own as well.
  virtual void check_values(const std::string& path) const;

  // Switches this module and every descendant between training and evaluation behaviour.
  void train(bool on = true);
  void eval() { train(false); }
  bool is_training() const { return training_; }

  void zero_grad() const;

 protected:
  Tensor& register_parameter(std::string name, Tensor t);
  Matrix& register_buffer(std::string name, Matrix* m);
  // A child registered under "" is transparent: its members appear under the parent's names
  // (a model that is one Sequential keeps the names its layers had before it was one).
  template <typename M>
  M& register_module(std::string name, M& m, ModuleRole role = ModuleRole::kBody) {
    children_.push_back({std::move(name), &m, role});
    return m;
  }
  // "name" under path, as named_parameters() joins them.
  static std::string child_path(const std::string& path, const std::string& name) {
    return path.empty() ? name : name.empty() ? path : path + "." + name;
  }

 private:
  void collect_parameters(const std::string& prefix,
                          std::vector<std::pair<std::string, Tensor>>& out) const;
  void collect_buffers(const std::string& prefix,
                       std::vector<std::pair<std::string, Matrix*>>& out);
  void collect_head_parameters(const std::string& prefix,
                               std::vector<std::pair<std::string, Tensor>>& out) const;

  struct Child {
    std::string name;
    Module* module;
    ModuleRole role;
  };

  bool training_ = true;
  std::vector<std::pair<std::string, Tensor>> params_;
  std::vector<std::pair<std::string, Matrix*>> buffers_;
  std::vector<Child> children_;
};

}  // namespace handretarget
