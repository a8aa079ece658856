#include <catch2/catch.hpp>

#include "handretarget/core/errors.h"
#include "handretarget/core/ops/elementwise.h"
#include "handretarget/core/ops/matmul.h"
#include "handretarget/core/ops/reduce.h"

using namespace handretarget;

TEST_CASE("backward accumulates through shared subexpressions", "[core]") {
  Tensor x(Matrix::Constant(1, 1, 3.0f), true);
  // y = x*x + x  -> dy/dx = 2x + 1 = 7
  Tensor y = add(mul(x, x), x);
  y.backward();
  CHECK(x.grad()(0, 0) == Approx(7.0f));
}

TEST_CASE("no-grad guard records nothing and restores the mode", "[core]") {
  Tensor x(Matrix::Constant(2, 2, 1.0f), true);
  {
    NoGradGuard g;
    CHECK_FALSE(grad_enabled());
    Tensor y = scale(x, 2.0f);
    CHECK_FALSE(y.requires_grad());
  }
  CHECK(grad_enabled());
  CHECK(scale(x, 2.0f).requires_grad());
}

TEST_CASE("backward on a deep chain does not recurse", "[core]") {
  Tensor x(Matrix::Constant(1, 1, 1.0f), true);
  Tensor y = x;
  for (int i = 0; i < 100000; ++i) y = scale(y, 1.0f);
  y.backward();
  CHECK(x.grad()(0, 0) == 1.0f);
}

TEST_CASE("backward needs a scalar or a matching seed", "[core]") {
  Tensor x(Matrix::Constant(2, 3, 1.0f), true);
  Tensor y = scale(x, 2.0f);
  CHECK_THROWS_AS(y.backward(), ShapeError);
  CHECK_THROWS_AS(y.backward(Matrix::Ones(3, 2)), ShapeError);
  y.backward(Matrix::Ones(2, 3));
  CHECK(x.grad()(1, 2) == 2.0f);
  CHECK_THROWS_AS(x.item(), ShapeError);
}

TEST_CASE("inputs without requires_grad get no gradient", "[core]") {
  Tensor a(Matrix::Constant(2, 2, 1.0f), true);
  Tensor b(Matrix::Constant(2, 2, 2.0f), false);
  sum(mul(a, b)).backward();
  CHECK(a.grad()(0, 0) == 2.0f);
  CHECK_FALSE(b.has_grad());
}
