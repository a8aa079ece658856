// Whole training steps of both published models under every CPU variant this machine runs
// (handretarget/core/cpu.h): each variant deterministic, all agreeing with baseline to float
// rounding (FMA and a different summation order in the products change the last bits); and
// data-parallel steps on two threads (BatchNorm and dropout across shards) against whole steps.
#include <catch2/catch.hpp>

#include <algorithm>
#include <vector>

#include "handretarget/core/cpu.h"
#include "handretarget/core/data_parallel.h"
#include "handretarget/core/parallel.h"
#include "handretarget/core/ops/reduce.h"
#include "handretarget/core/random.h"
#include "handretarget/data/encoding.h"
#include "handretarget/models/model.h"
#include "handretarget/train/optimizer.h"

using namespace handretarget;

namespace {

// Ten training steps (forward, weighted MSE, backward, Adam) of a model built from arch on fixed
// random data, whole or data-parallel (core/data_parallel.h, every step sharded); returns the
// losses, the first step's gradients and the final parameters and buffers.
struct Run {
  std::vector<float> losses;
  std::vector<Matrix> first_grads;
  std::vector<Matrix> params;
  std::vector<Matrix> buffers;  // BatchNorm's running statistics
};
Run train_steps(const nlohmann::json& arch, int threads = 1, bool data_parallel = false) {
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
  model->train();
  // kAlways: every step sharded (the epoch loop's kAuto runs the FCNN's BatchNorm whole after
  // its first step).
  DataParallelStep sharded(DataParallelStep::Mode::kAlways);
  const DataParallelStep::ShardLoss shard_loss = [&](const Tensor& xs, const Tensor& ys) {
    return weighted_mse(model->forward(xs), ys, wts);
  };
  Run r;
  for (int step = 0; step < 10; ++step) {
    adam.zero_grad();
    if (data_parallel) {
      r.losses.push_back(sharded.run(x, y, shard_loss));
    } else {
      Tensor loss = weighted_mse(model->forward(Tensor(x)), Tensor(y), wts);
      r.losses.push_back(loss.item());
      loss.backward();
    }
    if (step == 0) {
      for (const Tensor& p : model->parameters()) r.first_grads.push_back(p.grad());
    }
    adam.step();
  }
  for (const Tensor& p : model->parameters()) r.params.push_back(p.value());
  for (auto& [name, m] : model->named_buffers()) r.buffers.push_back(*m);
  return r;
}

double max_abs(const Matrix& m) { return m.size() == 0 ? 0.0 : m.cwiseAbs().maxCoeff(); }

// Data-parallel steps on two threads against whole steps on one, every variant.
void check_sharded_matches_whole(const char* type) {
  const nlohmann::json arch{{"type", type}};
  for (cpu::Variant v : cpu::supported_variants()) {
    cpu::ScopedVariant variant(v);
    CAPTURE(type, cpu::name(v));
    const Run one = train_steps(arch, 1), two = train_steps(arch, 2, true), again = train_steps(arch, 2, true);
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

void check_variants_agree(const nlohmann::json& arch) {
  Run base;
  {
    cpu::ScopedVariant scope(cpu::Variant::baseline);
    base = train_steps(arch);
  }
  for (cpu::Variant v : cpu::supported_variants()) {
    cpu::ScopedVariant scope(v);
    const Run r = train_steps(arch), again = train_steps(arch);
    CAPTURE(cpu::name(v));
    CHECK(r.losses == again.losses);  // deterministic per variant
    REQUIRE(r.params.size() == base.params.size());
    REQUIRE(r.first_grads.size() == base.first_grads.size());
    // One step, from the same weights: the kernels agree to float rounding. The first loss to
    // 1e-5 (relative), every gradient entry to 1e-5 of the largest gradient entry of the model.
    // Per tensor it could not be relative: the FCNN's first bias feeds BatchNorm, so its true
    // gradient is 0 and what is computed (~1e-8, against ~1e-2 elsewhere) is rounding noise.
    CHECK(r.losses[0] == Approx(base.losses[0]).epsilon(1e-5));
    double grad_scale = 0.0, grad_worst = 0.0;
    for (const Matrix& g : base.first_grads) grad_scale = std::max(grad_scale, max_abs(g));
    for (std::size_t i = 0; i < r.first_grads.size(); ++i)
      grad_worst = std::max(grad_worst, max_abs(r.first_grads[i] - base.first_grads[i]));
    CHECK(grad_worst <= 1e-5 * grad_scale);
    // Ten steps: that noise does not stay small. Adam moves each weight by ~lr whatever its
    // gradient's size, so the noise-level entries above move +-lr in directions set by their
    // last bits, and the runs drift apart slowly: the losses within 1e-3 (relative), as the
    // data-parallel steps below, whose other summation order does the same. How far a variant
    // drifts depends on how the compiler rounds the baseline (seen: 1e-6 with GCC 12 -O3,
    // 1.4e-4 to 4.2e-4 with clang 14 and the sanitizers).
    for (std::size_t i = 0; i < r.losses.size(); ++i) {
      CHECK(r.losses[i] == Approx(base.losses[i]).epsilon(1e-3));
    }
    // Ten Adam steps of lr 1e-3 move a weight by at most ~1e-2; rounding differences in the
    // gradients change each step's direction only in the last bits, except where m ~ 0 (the
    // update m / sqrt(v) then flips): allow 1e-3 absolute, a tenth of what ten steps can move.
    double worst = 0.0;
    for (std::size_t i = 0; i < r.params.size(); ++i)
      worst = std::max(worst, double((r.params[i] - base.params[i]).cwiseAbs().maxCoeff()));
    CHECK(worst <= 1e-3);
  }
}

}  // namespace

TEST_CASE("FCNN training steps agree across CPU variants", "[train][cpu]") {
  check_variants_agree({{"type", "fcnn"}});
}

TEST_CASE("Transformer training steps agree across CPU variants", "[train][cpu]") {
  check_variants_agree({{"type", "transformer"}});
}

TEST_CASE("FCNN: data-parallel steps on two threads match whole steps", "[train][cpu][data_parallel]") {
  check_sharded_matches_whole("fcnn");
}

TEST_CASE("Transformer: data-parallel steps on two threads match whole steps", "[train][cpu][data_parallel]") {
  check_sharded_matches_whole("transformer");
}

TEST_CASE("Whole training steps under two threads are deterministic and bit-identical to one thread",
          "[train][cpu][parallel]") {
  // Whole steps (what the epoch loop runs for the FCNN after its first step, and for one thread):
  // every op split (products by output feature or dW row, BatchNorm by column, GELU by row, Adam
  // by element, dropout masks by entry index) computes each value with the same operations in
  // the same order as one thread, so the results do not depend on the thread count.
  for (const char* type : {"fcnn", "transformer"}) {
    for (cpu::Variant v : cpu::supported_variants()) {
      cpu::ScopedVariant scope(v);
      const nlohmann::json arch{{"type", type}};
      const Run one = train_steps(arch, 1), two = train_steps(arch, 2);
      CAPTURE(type, cpu::name(v));
      CHECK(one.losses == two.losses);
      REQUIRE(one.params.size() == two.params.size());
      for (std::size_t i = 0; i < one.params.size(); ++i) CHECK(one.params[i] == two.params[i]);
    }
  }
}
