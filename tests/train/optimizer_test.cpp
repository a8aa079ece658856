#include <catch2/catch.hpp>

#include <cmath>

#include "handretarget/core/ops/elementwise.h"
#include "handretarget/core/ops/reduce.h"
#include "handretarget/core/parallel.h"
#include "handretarget/train/optimizer.h"

using namespace handretarget;

TEST_CASE("Adam matches torch.optim.Adam's update, weight decay included", "[train]") {
  // Two steps worked by hand from torch's formulas: g' = g + wd*p;
  // m = b1 m + (1-b1) g'; v = b2 v + (1-b2) g'^2; p -= lr/(1-b1^t) * m / (sqrt(v)/sqrt(1-b2^t) + eps).
  Tensor p(Matrix::Constant(1, 1, 1.0f), true);
  Adam adam({p}, {0.1f, 0.9f, 0.999f, 1e-8f, 0.5f});
  double pd = 1.0, m = 0, v = 0;
  for (int t = 1; t <= 3; ++t) {
    adam.zero_grad();
    const double g = 2.0 * pd;  // d/dp p^2
    Tensor loss = sum(Tensor::make_result("sq", p.value().array().square().matrix(), {p},
                                          [](Inputs& in, const Matrix& gr) {
                                            in[0].accumulate_grad(2.0f * gr.cwiseProduct(in[0].value()));
                                          }));
    loss.backward();
    adam.step();
    const double gg = g + 0.5 * pd;
    m = 0.9 * m + 0.1 * gg;
    v = 0.999 * v + 0.001 * gg * gg;
    pd -= 0.1 / (1 - std::pow(0.9, t)) * m / (std::sqrt(v) / std::sqrt(1 - std::pow(0.999, t)) + 1e-8);
    CHECK(p.value()(0, 0) == Approx(pd).epsilon(1e-5));
  }
  CHECK(adam.steps() == 3);
}

TEST_CASE("Adam state round-trips so training can resume exactly", "[train]") {
  Tensor p(Matrix::Constant(2, 2, 1.0f), true);
  Adam a({p}, {});
  p.accumulate_grad(Matrix::Constant(2, 2, 0.5f));
  a.step();
  Adam b({p}, {});
  b.set_state(a.state());
  CHECK(b.steps() == 1);
  Tensor q(Matrix::Constant(3, 1, 1.0f), true);
  Adam c({q}, {});
  CHECK_THROWS(c.set_state(a.state()));
}

TEST_CASE("ReduceLROnPlateau follows torch's patience, threshold and min_lr", "[train]") {
  ReduceLROnPlateau s({2, 0.5f, 0.2f, 1e-4f});
  float lr = 1.0f;
  lr = s.step(1.0f, lr);     // best = 1
  CHECK(lr == 1.0f);
  lr = s.step(0.99995f, lr);  // not better than 1*(1-1e-4): bad 1
  lr = s.step(1.0f, lr);      // bad 2
  CHECK(lr == 1.0f);
  lr = s.step(1.0f, lr);      // bad 3 > patience 2: reduce
  CHECK(lr == 0.5f);
  CHECK(s.bad_epochs() == 0);
  lr = s.step(0.5f, lr);      // improvement
  for (int i = 0; i < 3; ++i) lr = s.step(0.6f, lr);
  CHECK(lr == 0.25f);
  for (int i = 0; i < 3; ++i) lr = s.step(0.6f, lr);
  CHECK(lr == 0.2f);  // clamped at min_lr
  for (int i = 0; i < 3; ++i) lr = s.step(0.6f, lr);
  CHECK(lr == 0.2f);
}

TEST_CASE("Adam: a step split over two threads is bit-identical to one thread", "[train][parallel]") {
  const Matrix w0 = Matrix::Random(300, 70), g = Matrix::Random(300, 70);
  auto run = [&](int threads) {
    ScopedThreads scope(threads);
    Tensor p(w0, true);
    Adam adam({p}, AdamOptions{1e-2f, 0.9f, 0.999f, 1e-8f, 1e-3f});
    for (int s = 0; s < 3; ++s) {
      adam.zero_grad();
      sum(mul(p, Tensor(g))).backward();
      adam.step();
    }
    return Matrix(p.value());
  };
  CHECK(run(2) == run(1));
}
