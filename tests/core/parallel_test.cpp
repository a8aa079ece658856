// ScopedThreads and the ops that split over it: same results on every run for a thread count,
// and the same values (to float rounding) as one thread.
#include <catch2/catch.hpp>

#include <algorithm>
#include <utility>
#include <vector>

#include "handretarget/core/ops/activation.h"
#include "handretarget/core/ops/elementwise.h"
#include "handretarget/core/ops/matmul.h"
#include "handretarget/core/ops/norm.h"
#include "handretarget/core/ops/reduce.h"
#include "handretarget/core/parallel.h"
#include "support/gradcheck.h"

using namespace handretarget;
using handretarget::testing::check_gradients;
using handretarget::testing::random_matrix;

namespace {
struct Grads {
  Matrix y, dx, dw, db;
};
Grads linear_leaky_grads(const Matrix& x, const Matrix& w, const Matrix& b) {
  Tensor tx(x, true), tw(w, true), tb(b, true);
  Tensor y = linear_leaky_relu(tx, tw, tb, 0.01f);
  sum(square(y)).backward();
  return {y.value(), tx.grad(), tw.grad(), tb.grad()};
}
}  // namespace

TEST_CASE("ScopedThreads runs every part once, nests inline, restores the outer scope", "[core][parallel]") {
  CHECK(current_threads() == 1);
  {
    ScopedThreads two(2);
    CHECK(current_threads() == 2);
    std::vector<int> hits(2, 0);
    for (int round = 0; round < 100; ++round) two.run([&](int i) { ++hits[static_cast<std::size_t>(i)]; });
    CHECK(hits == std::vector<int>{100, 100});
    // Inside a part there is no scope: nested calls run inline, as one range. (Catch's CHECK is
    // not thread-safe, so parts only record what they saw.)
    std::vector<long> seen(4, -1);
    parallel_ranges(1000, 8, [&](long b, long e) {
      const std::size_t part = b == 0 ? 0 : 1;
      parallel_ranges(e - b, 1, [&](long b2, long e2) {
        seen[2 * part] = b2;
        seen[2 * part + 1] = e2 - (e - b);
      });
    });
    CHECK(seen == std::vector<long>{0, 0, 0, 0});
    {
      ScopedThreads one(1);
      CHECK(current_threads() == 1);
    }
    CHECK(current_threads() == 2);
  }
  CHECK(current_threads() == 1);
}

TEST_CASE("parallel_ranges2 covers both ranges exactly once for 1 to 4 threads", "[core][parallel]") {
  for (int threads = 1; threads <= 4; ++threads) {
    ScopedThreads scope(threads);
    for (const auto& [n0, n1] : {std::pair<long, long>{512, 256}, {40, 7}, {16, 0}, {1, 1000}}) {
      std::vector<int> hits0(static_cast<std::size_t>(n0), 0), hits1(static_cast<std::size_t>(n1), 0);
      parallel_ranges2(
          n0, [&](long b, long e) { for (long i = b; i < e; ++i) ++hits0[static_cast<std::size_t>(i)]; },
          n1, [&](long b, long e) { for (long i = b; i < e; ++i) ++hits1[static_cast<std::size_t>(i)]; }, 16);
      INFO(threads << " threads, n0 " << n0 << ", n1 " << n1);
      CHECK(std::count(hits0.begin(), hits0.end(), 1) == n0);
      CHECK(std::count(hits1.begin(), hits1.end(), 1) == n1);
    }
  }
}

TEST_CASE("linear_leaky_relu: two threads are deterministic and agree with one", "[core][parallel]") {
  Rng rng(3);
  const Matrix x = random_matrix(64, 48, rng), w = random_matrix(40, 48, rng), b = random_matrix(1, 40, rng);
  const Grads one = linear_leaky_grads(x, w, b);
  ScopedThreads two(2);
  const Grads a = linear_leaky_grads(x, w, b), c = linear_leaky_grads(x, w, b);
  CHECK(a.y == c.y);
  CHECK(a.dx == c.dx);
  CHECK(a.dw == c.dw);
  CHECK(a.db == c.db);
  CHECK(a.y.isApprox(one.y, 1e-6f));
  CHECK(a.dx.isApprox(one.dx, 1e-6f));
  CHECK(a.dw.isApprox(one.dw, 1e-6f));
  CHECK(a.db.isApprox(one.db, 1e-6f));
  ScopedThreads three(3);  // dx on one part, dW split over two
  const Grads t = linear_leaky_grads(x, w, b);
  CHECK(t.dx.isApprox(one.dx, 1e-6f));
  CHECK(t.dw.isApprox(one.dw, 1e-6f));
  CHECK(t.db.isApprox(one.db, 1e-6f));
}

TEST_CASE("batch_norm split by feature columns: two threads equal one exactly, gradients check", "[core][parallel][grad]") {
  Rng rng(5);
  // 64 x 2064 floats: above the size below which batch_norm does not split (2^17).
  const Index c = 2064;
  const Matrix x = random_matrix(64, c, rng), gamma = random_matrix(1, c, rng, 0.5, 1.5),
               beta = random_matrix(1, c, rng), up = random_matrix(64, c, rng);
  const auto run = [&](bool training) {
    Matrix rm = Matrix::Zero(1, c), rv = Matrix::Ones(1, c);
    Tensor tx(x, true), tg(gamma, true), tb(beta, true);
    Tensor y = batch_norm(tx, tg, tb, rm, rv, training, 0.1f, 1e-5f);
    sum(mul(y, Tensor(up))).backward();
    return std::vector<Matrix>{y.value(), tx.grad(), tg.grad(), tb.grad(), rm, rv};
  };
  for (const bool training : {true, false}) {
    const std::vector<Matrix> one = run(training);
    ScopedThreads two(2);
    const std::vector<Matrix> split = run(training);
    for (std::size_t i = 0; i < one.size(); ++i) CHECK(split[i] == one[i]);  // per-column arithmetic
    Matrix rm = Matrix::Zero(1, 40), rv = Matrix::Ones(1, 40);
    check_gradients(
        [&](const Inputs& in) { return batch_norm(in[0], in[1], in[2], rm, rv, training, 0.1f, 1e-5f); },
        {random_matrix(6, 40, rng), random_matrix(1, 40, rng, 0.5, 1.5), random_matrix(1, 40, rng)});
  }
}

TEST_CASE("gelu split by rows: two threads deterministic, equal to one to rounding, gradient checks", "[core][parallel][grad]") {
  Rng rng(6);
  const Matrix x = random_matrix(70, 33, rng, -3.0, 3.0), up = random_matrix(70, 33, rng);
  const auto run = [&] {
    Tensor tx(x, true);
    Tensor y = gelu(tx);
    sum(mul(y, Tensor(up))).backward();
    return std::pair<Matrix, Matrix>{y.value(), tx.grad()};
  };
  const auto one = run();
  ScopedThreads two(2);
  const auto split = run(), again = run();
  CHECK(split.first == again.first);
  CHECK(split.second == again.second);
  // A block that starts off a SIMD boundary (33 columns) takes Eigen's scalar erf/exp for a few
  // entries where one thread took the packet versions: equal to a few ulp, not bit for bit.
  CHECK(split.first.isApprox(one.first, 1e-6f));
  CHECK(split.second.isApprox(one.second, 1e-6f));
  check_gradients([](const Inputs& in) { return gelu(in[0]); }, {random_matrix(20, 7, rng)});
}

TEST_CASE("linear_leaky_relu: values and gradients, fused equals unfused", "[core][grad]") {
  Rng rng(4);
  // Pre-activations away from the kink at 0.
  Matrix x = random_matrix(5, 6, rng), w = random_matrix(7, 6, rng), b = random_matrix(1, 7, rng);
  const Matrix pre = (x * w.transpose()).rowwise() + b.row(0);
  for (Index i = 0; i < pre.size(); ++i) {
    if (std::abs(pre.data()[i]) < 0.05f) b(0, i % 7) += 0.2f;
  }
  const Tensor fused = linear_leaky_relu(Tensor(x), Tensor(w), Tensor(b), 0.1f);
  const Tensor plain = leaky_relu(linear(Tensor(x), Tensor(w), Tensor(b)), 0.1f);
  CHECK(fused.value().isApprox(plain.value(), 1e-6f));
  for (const bool threaded : {false, true}) {
    ScopedThreads threads(threaded ? 2 : 1);
    check_gradients([](const Inputs& in) { return linear_leaky_relu(in[0], in[1], in[2], 0.1f); },
                    {x, w, b});
  }
}

TEST_CASE("zero_grad then accumulate overwrites, grad() of a zeroed tensor is zero", "[core][grad]") {
  Tensor p(Matrix::Constant(2, 2, 1.0f), true);
  sum(scale(p, 3.0f)).backward();
  CHECK(p.grad() == Matrix::Constant(2, 2, 3.0f));
  p.zero_grad();
  CHECK(p.has_grad());
  CHECK(p.grad() == Matrix::Zero(2, 2));
  p.zero_grad();
  sum(scale(p, 2.0f)).backward();
  CHECK(p.grad() == Matrix::Constant(2, 2, 2.0f));
  sum(scale(p, 2.0f)).backward();
  CHECK(p.grad() == Matrix::Constant(2, 2, 4.0f));
  p.zero_grad();
  bool overwrite = false;
  Matrix* g = p.grad_for_write(&overwrite);
  REQUIRE(g != nullptr);
  CHECK(overwrite);
  g->setConstant(5.0f);
  CHECK(p.grad() == Matrix::Constant(2, 2, 5.0f));
  CHECK(Tensor(Matrix::Zero(1, 1)).grad_for_write(&overwrite) == nullptr);
}
