// The published FCNN (BatchNorm and dropout between its layers) and Transformer (dropout in every
// layer and on the attention weights) trained by data-parallel steps (core/data_parallel.h) on
// two threads: one step's gradients equal the whole batch's to float rounding, ten steps' losses
// stay close to one thread's, and a run repeats bit for bit; on every CPU variant this machine
// runs.
#include <catch2/catch.hpp>

#include <vector>

#include "handretarget/core/cpu.h"
#include "handretarget/core/data_parallel.h"
#include "handretarget/core/ops/reduce.h"
#include "handretarget/core/parallel.h"
#include "handretarget/core/random.h"
#include "handretarget/data/encoding.h"
#include "handretarget/models/model.h"
#include "handretarget/train/optimizer.h"

using namespace handretarget;

namespace {

struct Run {
  std::vector<float> losses;
  std::vector<Matrix> first_grads;  // after the first step
  std::vector<Matrix> params;       // after the last
  std::vector<Matrix> buffers;      // BatchNorm's running statistics after the last
};

Run train_steps(const nlohmann::json& arch, int threads, int steps) {
  ScopedThreads scope(threads);
  const HandLayout layout = HandLayout::from_letters("TIM");
  const auto enc = make_encoding(layout, {{"name", "euler-sincos"}});
  ModelIo io;
  io.frame_inputs = 4;
  io.context = 1;
  io.outputs = enc->n_encoded();
  io.finger_sizes = enc->finger_sizes();
  auto model = make_model(arch, io, 3);
  Rng rng(9);
  Matrix x(64, 4), y(64, io.outputs);
  for (Index i = 0; i < x.size(); ++i) x.data()[i] = rng.uniform_float();
  for (Index i = 0; i < y.size(); ++i) y.data()[i] = static_cast<float>(rng.normal()) * 0.5f;
  const RowVector wts = RowVector::Ones(io.outputs);
  Adam adam(model->parameters(), AdamOptions{1e-3f, 0.9f, 0.999f, 1e-8f, 1e-5f});
  // kAlways: every step sharded (kAuto, the epoch loop's, runs the FCNN's BatchNorm whole after
  // the first step).
  DataParallelStep step(DataParallelStep::Mode::kAlways);
  const DataParallelStep::ShardLoss loss = [&](const Tensor& xs, const Tensor& ys) {
    return weighted_mse(model->forward(xs), ys, wts);
  };
  model->train();
  Run r;
  for (int s = 0; s < steps; ++s) {
    adam.zero_grad();
    r.losses.push_back(step.run(x, y, loss));
    if (s == 0) {
      for (const Tensor& p : model->parameters()) r.first_grads.push_back(p.grad());
    }
    adam.step();
  }
  for (const Tensor& p : model->parameters()) r.params.push_back(p.value());
  for (auto& [name, m] : model->named_buffers()) r.buffers.push_back(*m);
  return r;
}

double max_abs(const Matrix& m) { return m.size() == 0 ? 0.0 : m.cwiseAbs().maxCoeff(); }

void check_sharded_matches_whole(const char* type) {
  const nlohmann::json arch{{"type", type}};
  for (cpu::Variant v : cpu::supported_variants()) {
    cpu::ScopedVariant variant(v);
    CAPTURE(type, cpu::name(v));
    const Run one = train_steps(arch, 1, 10), two = train_steps(arch, 2, 10), again = train_steps(arch, 2, 10);
    // One step: the gradients of two shards are the whole batch's but for the order in which
    // the rows' contributions are added (products over the batch, column sums): float rounding,
    // a few ulp of the largest entry of each gradient.
    REQUIRE(one.first_grads.size() == two.first_grads.size());
    double worst = 0.0;
    for (std::size_t i = 0; i < one.first_grads.size(); ++i) {
      const double scale = max_abs(one.first_grads[i]);
      if (scale == 0.0) {
        CHECK(max_abs(two.first_grads[i]) == 0.0);
        continue;
      }
      worst = std::max(worst, max_abs(two.first_grads[i] - one.first_grads[i]) / scale);
    }
    CHECK(worst <= 1e-4);
    // Ten steps: the losses stay within 1e-3 (relative). Not the CPU variants' 1e-4 and no bound
    // on the weights: the bias of the FCNN's first layer feeds BatchNorm, so its true gradient is
    // ~0 and what is computed (~1e-8, against ~1e-2 for the other gradients) is rounding noise,
    // which a shard's other summation order changes completely (measured: 230 of its 512
    // entries differ by more than 1%). Adam's first steps move each weight by ~lr whatever the
    // gradient's size, so those entries go +-lr at random and the runs drift apart slowly
    // (losses 1e-7 apart for five steps, 1.2e-4 after ten; the weights 1.6e-3), while the CPU
    // variants keep the rows' order and stay 1e-6 apart.
    for (std::size_t i = 0; i < one.losses.size(); ++i) CHECK(two.losses[i] == Approx(one.losses[i]).epsilon(1e-3));
    for (std::size_t i = 0; i < one.buffers.size(); ++i) CHECK(max_abs(two.buffers[i] - one.buffers[i]) <= 1e-3);
    // Run to run at two threads: bit for bit.
    CHECK(again.losses == two.losses);
    for (std::size_t i = 0; i < two.params.size(); ++i) CHECK(again.params[i] == two.params[i]);
    for (std::size_t i = 0; i < two.buffers.size(); ++i) CHECK(again.buffers[i] == two.buffers[i]);
  }
}

}  // namespace

TEST_CASE("FCNN: data-parallel steps on two threads match the whole batch's", "[train][data_parallel]") {
  check_sharded_matches_whole("fcnn");
}

TEST_CASE("Transformer: data-parallel steps on two threads match the whole batch's", "[train][data_parallel]") {
  check_sharded_matches_whole("transformer");
}
