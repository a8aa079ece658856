// The regression model interface every architecture implements, and the factory that builds
// one from its JSON options (a config's "model" object, or the model file's "architecture").
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "handretarget/nn/module.h"

namespace handretarget {

// What the data dictates about a model: sizes the config does not choose.
struct ModelIo {
  Index frame_inputs = 4;          // glove inputs per frame
  int context = 1;                 // frames per sample (oldest first, flattened)
  Index outputs = 0;               // encoded targets, or k synergy components
  std::vector<int> finger_sizes;   // encoded targets per finger (heads); sums to the encoded count
};

class Model : public Module {
 public:
  virtual std::string kind() const = 0;
  // Everything needed to rebuild this architecture with make_model (options and ModelIo).
  virtual nlohmann::json architecture() const = 0;
  virtual const ModelIo& io() const = 0;
  Index input_size() const { return io().frame_inputs * io().context; }
  Index output_size() const { return io().outputs; }
  // x:[n, input_size()] -> [n, output_size()]
  virtual Tensor forward(const Tensor& x) = 0;
  // The eval-mode forward as ONNX nodes: windows:[N, context, frame_inputs] (oldest frame
  // first) -> [N, output_size()]. The default throws ConfigError naming kind(): an architecture
  // exports once it lowers itself.
  virtual OnnxValue lower_onnx(const OnnxValue& windows) const;
  // The eval-mode forward as inference-plan steps (core/inference_plan.h): x is one sample,
  // [1, input_size()] -> [1, output_size()]. The default returns an undefined value: the
  // architecture has no lowering and compile_inference gives it the generic plan.
  virtual PlanValue lower_plan(PlanBuilder& b, const PlanValue& x) const;
};

// Size limits of every architecture's options (docs/reliability.md lists them): a layer at most
// kMaxLayerWidth wide, at most kMaxHiddenLayers hidden layers, and at most kMaxParameters
// parameters in all (1 GiB of float32 weights; training holds about four times that with the
// gradients and Adam's moments). Checked before anything is allocated, because an allocation
// that overcommitted memory lets through fails only later, when the kernel kills the process.
inline constexpr Index kMaxLayerWidth = 65536;
inline constexpr int kMaxContext = 256;  // frames per sample (ModelIo::context)
inline constexpr std::size_t kMaxHiddenLayers = 256;
inline constexpr double kMaxParameters = 268435456.0;  // 2^28

// Builds what `build` allocates for `what` (e.g. "fcnn") of `parameters` parameters:
// ConfigError naming the count, the bytes and `options_key` (what to make smaller) when the
// count is over kMaxParameters, or when an allocation fails (std::bad_alloc) anyway.
void build_within_budget(const std::string& what, double parameters, const std::string& options_key,
                         const std::function<void()>& build);

// options: {"type": "fcnn" | "transformer", ...architecture options}; unknown keys are
// ConfigErrors naming them. Parameters are drawn from a generator seeded with seed.
std::unique_ptr<Model> make_model(const nlohmann::json& options, const ModelIo& io,
                                  std::uint64_t seed);
// The parameter count of the model make_model(options, io, seed) builds, from the registered
// architecture's layer lists, without building it; ConfigError as make_model for bad options.
double model_parameter_count(const nlohmann::json& options, const ModelIo& io);
// Rebuilds from Model::architecture() (weights are then loaded by the model file).
std::unique_ptr<Model> model_from_architecture(const nlohmann::json& architecture);

}  // namespace handretarget
