// The published fully connected network:
//   Linear(in,512) LeakyReLU BatchNorm(512) | Linear(512,256) LeakyReLU Dropout(0.3) |
//   Linear(256,128) LeakyReLU Dropout(0.3) | Linear(128,64) LeakyReLU BatchNorm(64) | Linear(64,out)
// Hidden sizes and the layer after each activation ("batchnorm", "dropout" or "none") are options.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "handretarget/core/json_reader.h"
#include "handretarget/models/model.h"
#include "handretarget/nn/batch_norm.h"
#include "handretarget/nn/dropout.h"
#include "handretarget/nn/linear.h"
#include "handretarget/nn/sequential.h"

namespace handretarget {

// The layer after a hidden layer's activation; the model file and configs name it.
enum class FcnnBetween { kBatchNorm, kDropout, kNone };
inline constexpr EnumName<FcnnBetween> kFcnnBetweenNames[] = {
    {FcnnBetween::kBatchNorm, "batchnorm"}, {FcnnBetween::kDropout, "dropout"}, {FcnnBetween::kNone, "none"}};

struct FcnnOptions {
  std::vector<Index> hidden = {512, 256, 128, 64};
  std::vector<FcnnBetween> between = {FcnnBetween::kBatchNorm, FcnnBetween::kDropout, FcnnBetween::kDropout,
                                      FcnnBetween::kBatchNorm};
  float dropout = 0.3f;
  float leaky_slope = 0.01f;

  static FcnnOptions from_json(const nlohmann::json& j, const std::string& path);
  nlohmann::json to_json() const;
};

// The network as a list of layers: per hidden layer "fc<i>" (Linear with its LeakyReLU fused) and
// "bn<i>" or "drop<i>", then "out" (the head). Linear weights are drawn from rng when built, in
// this order; dropout streams derive from seed. ConfigError when options and io disagree.
std::vector<LayerSpec> fcnn_layers(const FcnnOptions& options, const ModelIo& io, std::uint64_t seed, Rng& rng);
// The parameter count of an Fcnn built from options and io, from its layer list, without
// building it.
double parameter_count(const FcnnOptions& options, const ModelIo& io);

class Fcnn : public Model {
 public:
  Fcnn(const FcnnOptions& options, const ModelIo& io, std::uint64_t seed);
  std::string kind() const override { return "fcnn"; }
  nlohmann::json architecture() const override;
  const ModelIo& io() const override { return io_; }
  Tensor forward(const Tensor& x) override;
  // Flatten [N, T, 4] to [N, 4T] (frame t in columns 4t..4t+3, as forward's input), then per
  // block Linear, LeakyRelu, BatchNorm (eval affine) or Dropout (identity), then the output layer.
  OnnxValue lower_onnx(const OnnxValue& windows) const override;
  // The same blocks as plan steps: each Linear a dense step with its LeakyReLU fused, each
  // BatchNorm folded into the next one, dropout nothing.
  PlanValue lower_plan(PlanBuilder& b, const PlanValue& x) const override;

  // Read access to the layers (views into the network's layer list).
  struct Block {
    const Linear* linear = nullptr;
    const BatchNorm1d* norm = nullptr;  // set when between is kBatchNorm
    const Dropout* drop = nullptr;      // set when between is kDropout
  };
  const std::vector<Block>& blocks() const { return blocks_; }
  const Linear& output_layer() const { return *out_; }
  const Sequential& layers() const { return *net_; }
  const FcnnOptions& options() const { return options_; }

 private:
  FcnnOptions options_;
  ModelIo io_;
  std::unique_ptr<Sequential> net_;  // registered transparently: its layers' names are the model's
  std::vector<Block> blocks_;
  const Linear* out_ = nullptr;
};

}  // namespace handretarget
