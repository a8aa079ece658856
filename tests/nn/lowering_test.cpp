// Each nn/ module's lower_plan, alone in a plan (core/inference_plan.h), against its eval-mode
// forward; and the builder's rules (a pending affine, in-place steps, the caller's input).
//
// Tolerance as tests/models/inference_test.cpp: the plan's packed products sum in another order
// than the graph's (and BatchNorm folded into a dense layer rounds differently), so we accept
// |plan - forward| <= 1e-5 * max(1, max |forward|).
#include <stdexcept>

#include <catch2/catch.hpp>

#include "handretarget/core/errors.h"
#include "handretarget/core/inference_plan.h"
#include "handretarget/core/ops/activation.h"
#include "handretarget/core/ops/elementwise.h"
#include "handretarget/nn/attention.h"
#include "handretarget/nn/batch_norm.h"
#include "handretarget/nn/dropout.h"
#include "handretarget/nn/layer_norm.h"
#include "handretarget/nn/linear.h"
#include "handretarget/nn/transformer_layer.h"
#include "nn/nn_test_util.h"

using namespace handretarget;
using namespace handretarget::test;

namespace {

// x [rows, in] is one sample: the plan's input is its floats, row after row.
struct Lowered {
  PlanBuilder b;
  PlanValue x;
  Lowered(Index rows, Index cols) : b(rows * cols), x(b.input().reshape(rows, cols)) {}
  // The plan computing y, run on x -> [y.rows(), y.cols()].
  Matrix run(const PlanValue& y, const Matrix& input) {
    const Index rows = y.rows(), cols = y.cols();
    const auto plan = b.finish(y);
    REQUIRE(plan->input_size() == input.size());
    Matrix out(rows, cols);
    plan->run(input.data(), out.data(), *plan->make_workspace());
    return out;
  }
};

void check_close(const Matrix& got, const Matrix& want) {
  REQUIRE(got.rows() == want.rows());
  REQUIRE(got.cols() == want.cols());
  const float scale = std::max(1.0f, want.cwiseAbs().maxCoeff());
  const float worst = (got - want).cwiseAbs().maxCoeff();
  CAPTURE(worst, scale);
  CHECK(worst <= 1e-5f * scale);
}

}  // namespace

TEST_CASE("Linear lowers to one dense step, activation and residual fused", "[nn][lowering]") {
  Rng rng(1);
  Linear lin({.in = 7, .out = 7, .bias = true}, rng);
  randomize(lin, rng);
  const Matrix x = random_matrix(3, 7, rng, -2, 2);
  const Tensor ref = lin.forward(Tensor(x));
  SECTION("plain") {
    Lowered l(3, 7);
    check_close(l.run(lin.lower_plan(l.b, l.x), x), ref.value());
  }
  SECTION("GELU") {
    Lowered l(3, 7);
    check_close(l.run(lin.lower_plan(l.b, l.x, {.act = PlanAct::gelu}), x), gelu(ref).value());
  }
  SECTION("LeakyReLU after the residual") {
    Lowered l(3, 7);
    const PlanValue y = lin.lower_plan(l.b, l.x, {.act = PlanAct::leaky_relu, .slope = 0.1f, .residual = l.x});
    check_close(l.run(y, x), leaky_relu(add(ref, Tensor(x)), 0.1f).value());
  }
  SECTION("without a bias") {
    Linear nob({.in = 7, .out = 5, .bias = false}, rng);
    Lowered l(3, 7);
    check_close(l.run(nob.lower_plan(l.b, l.x), x), nob.forward(Tensor(x)).value());
  }
}

TEST_CASE("BatchNorm1d lowers to its eval affine, folded into the next dense layer", "[nn][lowering]") {
  Rng rng(2);
  BatchNorm1d bn({.features = 6});
  randomize(bn, rng);
  for (auto& [name, m] : bn.named_buffers()) {
    const bool var = name == "running_var";
    for (Index i = 0; i < m->size(); ++i) {
      m->data()[i] = var ? 0.2f + 2.0f * rng.uniform_float() : 2.0f * rng.uniform_float() - 1.0f;
    }
  }
  bn.eval();
  Linear lin({.in = 6, .out = 4, .bias = true}, rng);
  randomize(lin, rng);
  const Matrix x = random_matrix(3, 6, rng, -2, 2);
  const Tensor normed = bn.forward(Tensor(x));
  SECTION("alone: the affine is computed at the end") {
    Lowered l(3, 6);
    check_close(l.run(bn.lower_plan(l.b, l.x), x), normed.value());
  }
  SECTION("before a dense layer: folded into its weights") {
    Lowered l(3, 6);
    check_close(l.run(lin.lower_plan(l.b, bn.lower_plan(l.b, l.x)), x), lin.forward(normed).value());
  }
  SECTION("before a LayerNorm: computed for it") {
    LayerNorm ln({.features = 6});
    randomize(ln, rng);
    Lowered l(3, 6);
    check_close(l.run(ln.lower_plan(l.b, bn.lower_plan(l.b, l.x)), x), ln.forward(normed).value());
  }
}

TEST_CASE("Dropout lowers to nothing", "[nn][lowering]") {
  Dropout drop({.p = 0.5f, .seed = 3});
  drop.eval();
  Rng rng(3);
  const Matrix x = random_matrix(2, 5, rng);
  Lowered l(2, 5);
  const PlanValue y = drop.lower_plan(l.b, l.x);
  CHECK(l.run(y, x) == x);  // the input copied to the output, bit for bit
}

TEST_CASE("LayerNorm lowers to an in-place step that leaves the caller's input alone",
          "[nn][lowering]") {
  Rng rng(4);
  LayerNorm ln({.features = 8});
  randomize(ln, rng);
  const Matrix x = random_matrix(4, 8, rng, -3, 3);
  const Matrix keep = x;
  Lowered l(4, 8);
  check_close(l.run(ln.lower_plan(l.b, l.x), x), ln.forward(Tensor(x)).value());
  CHECK(x == keep);
}

TEST_CASE("MultiheadAttention lowers for one key (folded) and several, for the last queries",
          "[nn][lowering][transformer]") {
  Rng rng(5);
  const Index d = 8;
  MultiheadAttention mha({.d_model = d, .heads = 2}, rng);
  randomize(mha, rng);
  mha.eval();
  SECTION("one frame: out_proj(V x) as one dense layer, with a residual") {
    const Matrix x = random_matrix(1, d, rng);
    Lowered l(1, d);
    const PlanValue y = mha.lower_plan(l.b, l.x, 1, {.residual = l.x});
    check_close(l.run(y, x), mha.forward(Tensor(x), 1, 1).value() + x);
  }
  const Index seq = GENERATE(2, 5);
  const Index queries = GENERATE(1, 2);
  CAPTURE(seq, queries);
  const Matrix x = random_matrix(seq, d, rng);
  const Matrix ref = mha.forward(Tensor(x), 1, seq).value().bottomRows(queries);
  Lowered l(seq, d);
  check_close(l.run(mha.lower_plan(l.b, l.x, queries), x), ref);
}

TEST_CASE("TransformerEncoderLayer lowers for all rows or only the newest", "[nn][lowering][transformer]") {
  Rng rng(6);
  TransformerEncoderLayer layer({.d_model = 8, .heads = 2, .ff = 12, .dropout = 0.3f, .seed = 1}, rng);
  randomize(layer, rng);
  layer.eval();
  const Index seq = GENERATE(1, 4);
  const Index rows = GENERATE(1, 4);
  if (rows > seq) return;
  CAPTURE(seq, rows);
  const Matrix x = random_matrix(seq, 8, rng);
  const Matrix ref = layer.forward(Tensor(x), 1, seq).value().bottomRows(rows);
  Lowered l(seq, 8);
  check_close(l.run(layer.lower_plan(l.b, l.x, rows), x), ref);
}

TEST_CASE("PlanBuilder refuses a value an in-place step has overwritten", "[nn][lowering]") {
  Rng rng(7);
  Linear lin({.in = 4, .out = 4, .bias = true}, rng);
  LayerNorm ln({.features = 4});
  Lowered l(1, 4);
  const PlanValue h = lin.lower_plan(l.b, l.x);
  const PlanValue normed = ln.lower_plan(l.b, h);  // overwrites h's buffer
  CHECK_THROWS_AS(lin.lower_plan(l.b, h), std::logic_error);
  CHECK_THROWS_AS(lin.lower_plan(l.b, h.last_rows(1)), std::logic_error);
  CHECK_NOTHROW(lin.lower_plan(l.b, normed));
  CHECK_THROWS_AS(l.x.reshape(3, 2), ShapeError);
}
