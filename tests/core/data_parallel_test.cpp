// The data-parallel step (core/data_parallel.h): a batch cut into shards on their own threads
// gives the whole batch's gradients, BatchNorm statistics and dropout masks (to float rounding),
// deterministically; the team call it runs on; a failing shard.
#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <thread>
#include <vector>

#include "handretarget/core/data_parallel.h"
#include "handretarget/core/ops/dropout.h"
#include "handretarget/core/ops/elementwise.h"
#include "handretarget/core/ops/matmul.h"
#include "handretarget/core/ops/norm.h"
#include "handretarget/core/ops/reduce.h"
#include "handretarget/core/parallel.h"
#include "handretarget/core/random.h"
#include "support/gradcheck.h"

using namespace handretarget;
using handretarget::testing::random_matrix;

namespace {

// A small network with what couples a batch's rows: linear, BatchNorm (batch statistics in
// training), dropout, linear, then MSE (a mean over rows).
struct Net {
  Tensor w1, b1, gamma, beta, w2, b2;
  Matrix running_mean, running_var;
  Rng drop_rng{77};
  explicit Net(bool with_dropout, bool with_norm = true) : use_dropout(with_dropout), use_norm(with_norm) {
    Rng rng(5);
    w1 = Tensor(random_matrix(24, 6, rng, -0.5, 0.5), true);
    b1 = Tensor(random_matrix(1, 24, rng, -0.1, 0.1), true);
    gamma = Tensor(random_matrix(1, 24, rng, 0.5, 1.5), true);
    beta = Tensor(random_matrix(1, 24, rng, -0.2, 0.2), true);
    w2 = Tensor(random_matrix(3, 24, rng, -0.5, 0.5), true);
    b2 = Tensor(random_matrix(1, 3, rng, -0.1, 0.1), true);
    running_mean = Matrix::Zero(1, 24);
    running_var = Matrix::Ones(1, 24);
  }
  bool use_dropout;
  bool use_norm;
  std::vector<Tensor> params() const { return {w1, b1, gamma, beta, w2, b2}; }
  Tensor loss(const Tensor& x, const Tensor& y) {
    Tensor h = linear_leaky_relu(x, w1, b1, 0.01f);
    if (use_norm) h = batch_norm(h, gamma, beta, running_mean, running_var, true, 0.1f, 1e-5f);
    if (use_dropout) h = dropout(h, 0.3f, true, drop_rng);
    return mse(linear(h, w2, b2), y);
  }
};

struct StepResult {
  float loss = 0.0f;
  std::vector<Matrix> grads;
  Matrix running_mean, running_var;
  std::uint64_t next_key = 0;  // the dropout generator's next draw after the step
};

// `steps` steps of a fresh Net on the batch under `threads` threads, into the same gradients
// and with one step object (its first step runs as a team, the others as it learnt).
StepResult run_steps(const Matrix& x, const Matrix& y, int threads, bool with_dropout,
                     bool with_norm = true, int steps = 1) {
  ScopedThreads scope(threads);
  Net net(with_dropout, with_norm);
  DataParallelStep step;
  StepResult r;
  for (int s = 0; s < steps; ++s) {
    r.loss = step.run(x, y, [&](const Tensor& xs, const Tensor& ys) { return net.loss(xs, ys); });
  }
  for (const Tensor& p : net.params()) r.grads.push_back(p.grad());
  r.running_mean = net.running_mean;
  r.running_var = net.running_var;
  r.next_key = net.drop_rng.next_u64();
  return r;
}

struct Batch {
  Matrix x, y;
};
Batch random_batch(std::uint64_t seed) {
  Rng rng(seed);
  Batch b;
  b.x = random_matrix(64, 6, rng, -2, 2);
  b.y = random_matrix(64, 3, rng, -1, 1);
  return b;
}

double max_abs(const Matrix& m) { return m.cwiseAbs().maxCoeff(); }

// Gradients of a sharded step against the whole batch's: float rounding of sums over 64 rows
// in another order, relative to the gradient's size.
void check_close(const StepResult& a, const StepResult& b, double rel) {
  CHECK(a.loss == Approx(b.loss).epsilon(1e-5));
  REQUIRE(a.grads.size() == b.grads.size());
  for (std::size_t i = 0; i < a.grads.size(); ++i) {
    CAPTURE(i);
    CHECK(max_abs(a.grads[i] - b.grads[i]) <= rel * max_abs(b.grads[i]));
  }
  CHECK(max_abs(a.running_mean - b.running_mean) <= 1e-6 * (1 + max_abs(b.running_mean)));
  CHECK(max_abs(a.running_var - b.running_var) <= 1e-6 * (1 + max_abs(b.running_var)));
}

}  // namespace

TEST_CASE("run_team runs part i on thread i, all parts at once", "[core][parallel][data_parallel]") {
  ScopedThreads two(2);
  for (int round = 0; round < 50; ++round) {
    std::vector<std::thread::id> ids(2);
    std::atomic<bool> flag{false};
    bool part0_saw_part1 = false;
    two.run_team([&](int i) {
      ids[static_cast<std::size_t>(i)] = std::this_thread::get_id();
      if (i == 1) {
        flag.store(true);
        return;
      }
      // Part 0 waits for part 1 (bounded, so a wrong scheduler fails instead of hanging): with
      // claimed parts the caller could be the one to run part 1, after part 0.
      const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
      while (!flag.load() && std::chrono::steady_clock::now() < until) std::this_thread::yield();
      part0_saw_part1 = flag.load();
    });
    CHECK(part0_saw_part1);
    CHECK(ids[0] == std::this_thread::get_id());
    CHECK(ids[1] != ids[0]);
  }
}

TEST_CASE("data-parallel step: BatchNorm over two shards equals the whole batch's", "[core][data_parallel]") {
  const auto [x, y] = random_batch(3);
  const StepResult whole = run_steps(x, y, 1, false);
  const StepResult sharded = run_steps(x, y, 2, false);
  check_close(sharded, whole, 1e-5);
  // Run to run: bit-identical.
  const StepResult again = run_steps(x, y, 2, false);
  CHECK(again.loss == sharded.loss);
  for (std::size_t i = 0; i < again.grads.size(); ++i) CHECK(again.grads[i] == sharded.grads[i]);

  // What the check would see with per-shard statistics (each half normalised by itself): the
  // two halves' steps, each weighted by its half of the rows, are far outside that tolerance.
  StepResult halves;
  {
    Net net(false);
    DataParallelStep step;
    for (Index b : {Index{0}, Index{32}}) {
      step.run(x.middleRows(b, 32), y.middleRows(b, 32),
               [&](const Tensor& xs, const Tensor& ys) { return scale(net.loss(xs, ys), 0.5f); });
    }
    for (const Tensor& p : net.params()) halves.grads.push_back(p.grad());
  }
  double worst = 0.0;
  for (std::size_t i = 0; i < halves.grads.size(); ++i) {
    worst = std::max(worst, max_abs(halves.grads[i] - whole.grads[i]) / max_abs(whole.grads[i]));
  }
  CHECK(worst > 1e-3);
}

TEST_CASE("data-parallel step: dropout masks do not depend on the sharding", "[core][data_parallel]") {
  const auto [x, y] = random_batch(4);
  const StepResult whole = run_steps(x, y, 1, true);
  const StepResult sharded = run_steps(x, y, 2, true);
  check_close(sharded, whole, 1e-5);
  // The generator advanced once for the step, as for the whole batch.
  CHECK(sharded.next_key == whole.next_key);
  for (int threads : {3, 4}) {
    CAPTURE(threads);
    check_close(run_steps(x, y, threads, true), whole, 1e-5);
  }
}

TEST_CASE("data-parallel step: steps without BatchNorm (claimed shards after the first) match the whole batch's",
          "[core][data_parallel]") {
  // A Batch, not structured bindings: clang before 16 cannot capture those in a lambda.
  const Batch b = random_batch(6);
  // Three steps: the first runs as a team, the others as claimed parts; each draws its masks.
  const auto three_steps = [&](int threads) { return run_steps(b.x, b.y, threads, true, false, 3); };
  const StepResult whole = three_steps(1), two = three_steps(2);
  check_close(two, whole, 1e-5);
  CHECK(two.next_key == whole.next_key);
  const StepResult again = three_steps(2);
  CHECK(again.loss == two.loss);
  for (std::size_t i = 0; i < again.grads.size(); ++i) CHECK(again.grads[i] == two.grads[i]);
}

TEST_CASE("data-parallel step: one thread or a small batch runs whole, bit-identical to a plain step",
          "[core][data_parallel]") {
  const auto [x, y] = random_batch(8);
  Net plain(true);
  Tensor l = plain.loss(Tensor(x), Tensor(y));
  l.backward();
  const StepResult one = run_steps(x, y, 1, true);
  CHECK(one.loss == l.item());
  const std::vector<Tensor> ps = plain.params();
  for (std::size_t i = 0; i < ps.size(); ++i) CHECK(one.grads[i] == ps[i].grad());
  {
    ScopedThreads two(2);
    DataParallelStep step;
    CHECK(step.shards_for(64) == 2);
    CHECK(step.shards_for(2 * DataParallelStep::kMinShardRows - 1) == 1);
    CHECK(DataParallelStep(DataParallelStep::Mode::kWhole).shards_for(64) == 1);
    // kAuto: a model whose shards exchange (BatchNorm) runs whole after its first step.
    Net net(false);
    CHECK(step.shards_for(64) == 2);
    step.run(x, y, [&](const Tensor& xs, const Tensor& ys) { return net.loss(xs, ys); });
    CHECK(step.shards_for(64) == 1);
    DataParallelStep always(DataParallelStep::Mode::kAlways);
    always.run(x, y, [&](const Tensor& xs, const Tensor& ys) { return net.loss(xs, ys); });
    CHECK(always.shards_for(64) == 2);
  }
}

TEST_CASE("data-parallel step: a shard's exception reaches the caller, and the team still works",
          "[core][data_parallel]") {
  const auto [x, y] = random_batch(9);
  ScopedThreads two(2);
  Net net(false);
  DataParallelStep step;
  // Shard 1 fails before its BatchNorm, where shard 0 waits for it.
  CHECK_THROWS_WITH(step.run(x, y,
                             [&](const Tensor& xs, const Tensor& ys) {
                               if (detail::current_shard()->index == 1) throw std::runtime_error("shard 1 failed");
                               return net.loss(xs, ys);
                             }),
                    "shard 1 failed");
  const float l = step.run(x, y, [&](const Tensor& xs, const Tensor& ys) { return net.loss(xs, ys); });
  CHECK(std::isfinite(l));
}
