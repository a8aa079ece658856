// One training epoch on 10,000 rows at batch 64 (the training rows of docs/performance.md's
// table): the published FCNN and the published Transformer (context 1 and 4) on the 3-finger
// euler-sincos targets (40 outputs).
//
// The loop is the trainer's inner loop (lib/src/train/epoch_loop.cpp): shuffle, gather a batch,
// forward, weighted MSE (sin columns weighted 2) and backward as one data-parallel step, Adam
// step. Data are random (speed does not depend on values), so no recording is needed. Arg
// "threads" is training.threads.
#include <memory>
#include <numeric>
#include <vector>

#include <benchmark/benchmark.h>

#include "handretarget/core/data_parallel.h"
#include "handretarget/core/ops/reduce.h"
#include "handretarget/core/parallel.h"
#include "handretarget/core/random.h"
#include "handretarget/data/encoding.h"
#include "handretarget/models/model.h"
#include "handretarget/train/optimizer.h"

namespace hr = handretarget;

namespace {

constexpr hr::Index kRows = 10000;
constexpr hr::Index kBatch = 64;

struct Setup {
  std::unique_ptr<hr::Model> model;
  hr::Matrix x, y;
  hr::RowVector w;
};

Setup make_setup(const nlohmann::json& arch, int context) {
  const hr::HandLayout layout = hr::HandLayout::from_letters("TIM");
  const auto enc = hr::make_encoding(layout, {{"name", "euler-sincos"}});
  hr::ModelIo io;
  io.frame_inputs = 4;
  io.context = context;
  io.outputs = enc->n_encoded();
  io.finger_sizes = enc->finger_sizes();
  Setup s;
  s.model = hr::make_model(arch, io, 0);
  hr::Rng rng(1);
  s.x.resize(kRows, 4 * context);
  for (hr::Index i = 0; i < s.x.size(); ++i) s.x.data()[i] = rng.uniform_float();
  s.y.resize(kRows, io.outputs);
  for (hr::Index i = 0; i < s.y.size(); ++i) s.y.data()[i] = static_cast<float>(rng.normal());
  s.w = hr::RowVector::Ones(io.outputs);
  const auto names = enc->column_names();
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i].size() > 4 && names[i].compare(names[i].size() - 4, 4, ".sin") == 0) {
      s.w(static_cast<hr::Index>(i)) = 2.0f;
    }
  }
  return s;
}

void run_epochs(benchmark::State& state, const nlohmann::json& arch, int context) {
  hr::ScopedThreads threads(static_cast<int>(state.range(0)));
  Setup s = make_setup(arch, context);
  hr::Adam adam(s.model->parameters(), hr::AdamOptions{1e-3f, 0.9f, 0.999f, 1e-8f, 1e-5f});
  hr::Rng shuffle_rng(7);
  std::vector<hr::Index> order(static_cast<std::size_t>(kRows));
  std::iota(order.begin(), order.end(), hr::Index{0});
  hr::Matrix xb, yb;
  // As the epoch loop: data-parallel over the threads (core/data_parallel.h).
  hr::DataParallelStep step;
  const hr::DataParallelStep::ShardLoss loss = [&](const hr::Tensor& x, const hr::Tensor& y) {
    return hr::weighted_mse(s.model->forward(x), y, s.w);
  };
  s.model->train();
  double loss_sum = 0.0;
  for (auto _ : state) {
    for (std::size_t i = order.size(); i > 1; --i) {
      std::swap(order[i - 1], order[static_cast<std::size_t>(shuffle_rng.below(i))]);
    }
    for (hr::Index at = 0; at < kRows; at += kBatch) {
      const hr::Index b = std::min(kBatch, kRows - at);
      if (b < 2) break;
      xb.resize(b, s.x.cols());
      yb.resize(b, s.y.cols());
      for (hr::Index i = 0; i < b; ++i) {
        xb.row(i) = s.x.row(order[static_cast<std::size_t>(at + i)]);
        yb.row(i) = s.y.row(order[static_cast<std::size_t>(at + i)]);
      }
      adam.zero_grad();
      loss_sum += step.run(xb, yb, loss);
      adam.step();
    }
  }
  benchmark::DoNotOptimize(loss_sum);
  state.SetItemsProcessed(state.iterations() * kRows);
  state.counters["rows"] = static_cast<double>(kRows);
}

void BM_TrainEpochFcnn(benchmark::State& state) { run_epochs(state, {{"type", "fcnn"}}, 1); }
BENCHMARK(BM_TrainEpochFcnn)->ArgName("threads")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_TrainEpochTransformer(benchmark::State& state) {
  run_epochs(state, {{"type", "transformer"}}, static_cast<int>(state.range(1)));
}
BENCHMARK(BM_TrainEpochTransformer)->ArgNames({"threads", "context"})->Args({1, 1})->Args({2, 1})
    ->Args({2, 4})->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
