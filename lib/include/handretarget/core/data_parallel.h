// A data-parallel training step: forward, loss and backward of a whole batch, cut into one
// contiguous shard of rows per thread of the caller's ScopedThreads (core/parallel.h).
//
// Each thread runs the whole model on its shard (whole layers: no op splits its work further),
// so a step costs one team call instead of a parallel region per product. The shards share the
// parameter tensors read-only: on worker shards a parameter's gradient goes to that shard's own
// buffer (Tensor::accumulate_grad redirects it), and after the shards the buffers are added into
// the parameters' gradients in shard order, so the result is deterministic for a thread count.
// What couples the rows of a batch is made whole-batch again:
//   - the loss: it must be a mean over the batch's rows (of a per-row term); each shard's loss is
//     scaled by its share of the rows, so the shards' sum is the whole batch's loss;
//   - BatchNorm in training (core/ops/norm.cpp): the shards exchange their column statistics in
//     forward and their column sums in backward, so every shard normalises with the whole batch's
//     mean and variance; the running statistics are updated once, by shard 0;
//   - dropout masks (core/ops/dropout.cpp, also attention's): a module's generator is drawn once
//     per step for all shards, and entry i of a shard's mask is entry (first row's entry + i) of
//     the whole batch's, so the masks do not depend on the sharding.
// Shards that exchange statistics (BatchNorm) run at once, one per thread, and wait for each
// other; without exchanges (learnt from the first step: a DataParallelStep serves one model) they
// run as claimed parts, so a worker that has lost its core delays nothing on a busy machine.
// Mode::kAuto (the default) runs a model with exchanges whole after its first step.
// One thread, or a batch too small to cut, runs the step whole on the caller, exactly as before
// (bit-identical). With more shards the values differ from the whole batch's by float rounding
// only (the column sums and the products add the rows in another order).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>

#include "handretarget/core/tensor.h"

namespace handretarget {

class Rng;
namespace detail {
struct StepState;
}  // namespace detail

class DataParallelStep {
 public:
  enum class Mode {
    kWhole,   // every step runs whole (a loss that is not a mean over rows)
    // Shards without exchanges; a model whose shards exchange (BatchNorm) runs whole from its
    // second step on: barrier-coupled shards measured slower than the whole step's claimed op
    // parts on a busy machine (docs/performance.md, "FCNN training").
    kAuto,
    kAlways,  // shards, exchanges or not
  };
  explicit DataParallelStep(Mode mode = Mode::kAuto);
  ~DataParallelStep();
  DataParallelStep(const DataParallelStep&) = delete;
  DataParallelStep& operator=(const DataParallelStep&) = delete;

  // The loss of some rows of the batch (x, y: those rows) -> [1,1], a mean over them. It is
  // called on the shards' threads at once: it must only read shared state (the model's modules
  // are fine: their running statistics and generators are handled as above).
  using ShardLoss = std::function<Tensor(const Tensor& x, const Tensor& y)>;

  // Forward, loss and backward of the batch x:[b, in], y:[b, out]; the gradients are added into
  // the parameters' gradients as one backward of the whole batch would. Returns the batch's loss
  // value. An exception of any shard is rethrown here (the first shard's first).
  float run(const Matrix& x, const Matrix& y, const ShardLoss& loss);

  // How many shards run() cuts a batch of `rows` rows into under the current scope (the next
  // step's, as far as learnt).
  int shards_for(Index rows) const;

  // The fewest rows a shard gets: below that a shard's work is shorter than the exchanges cost.
  static constexpr Index kMinShardRows = 8;

 private:
  Mode mode_;
  std::unique_ptr<detail::StepState> state_;
};

namespace detail {

// The shard the calling thread runs, inside DataParallelStep::run with more than one shard;
// null everywhere else.
struct ShardInfo {
  int index = 0;
  int count = 1;
  Index first = 0;  // the shard's rows are [first, first + rows) of the batch's total
  Index rows = 0;
  Index total = 0;
};
const ShardInfo* current_shard();

// rng.next_u64() as the whole batch's step would draw it: on a shard, the k-th call for one
// generator returns the same key on every shard and advances the generator once per step.
std::uint64_t shard_rng_key(Rng& rng);

// Every shard passes n floats and gets the count shards' arrays, in shard order (the caller's
// own included). Every shard must make the same calls with the same n, in the same order. The
// arrays stay valid until the shard's next-but-one call.
const float* const* shard_all_gather(const float* mine, long n);

}  // namespace detail

}  // namespace handretarget
