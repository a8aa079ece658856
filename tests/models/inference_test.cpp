// compile_inference's plans (each model lowered through core/inference_plan.h) against the
// eval-mode training graph (the generic plan) and, bit for bit, against the hand-written plans
// they replaced (legacy_plans.h); and a model without a lowering on the generic path.
//
// Tolerance: the plans reorder float sums (BatchNorm folded into the next layer's weights,
// out_proj folded into V at context 1), which moves results by a few float ulps per layer;
// we accept |plan - graph| <= 1e-5 * max(1, max |graph|) over every output.
#include <memory>
#include <vector>

#include <catch2/catch.hpp>

#include "handretarget/core/random.h"
#include "handretarget/data/encoding.h"
#include "handretarget/models/inference.h"
#include "handretarget/models/model.h"
#include "legacy_plans.h"

using namespace handretarget;

namespace {

ModelIo io_for(const char* letters, int context) {
  const auto enc = make_encoding(HandLayout::from_letters(letters), {{"name", "euler-sincos"}});
  ModelIo io;
  io.context = context;
  io.outputs = enc->n_encoded();
  io.finger_sizes = enc->finger_sizes();
  return io;
}

// Moves every parameter and buffer away from its initial value (BatchNorm gamma 1 / beta 0 /
// running stats 0 and 1, zero attention biases), so that folding them is actually exercised.
void perturb(Model& m, std::uint64_t seed) {
  Rng rng(seed);
  for (auto& [name, value] : m.named_state()) {
    const bool variance = name.find("running_var") != std::string::npos;
    for (Index i = 0; i < value->size(); ++i) {
      float& v = value->data()[i];
      v = variance ? 0.2f + 2.0f * rng.uniform_float() : v + 0.1f * (2.0f * rng.uniform_float() - 1.0f);
    }
  }
}

void check_plan_matches_graph(Model& m, int samples = 20) {
  m.eval();
  const auto fast = compile_inference(m);
  const auto graph = compile_generic_inference(m);
  REQUIRE(fast->input_size() == m.input_size());
  REQUIRE(fast->output_size() == m.output_size());
  auto ws = fast->make_workspace();
  auto ws2 = fast->make_workspace();
  auto gws = graph->make_workspace();
  Rng rng(99);
  std::vector<float> x(static_cast<std::size_t>(m.input_size()));
  std::vector<float> y(static_cast<std::size_t>(m.output_size())), y2(y.size()), ref(y.size());
  for (int s = 0; s < samples; ++s) {
    for (float& v : x) v = rng.uniform_float();
    fast->run(x.data(), y.data(), *ws);
    graph->run(x.data(), ref.data(), *gws);
    float scale = 1.0f, worst = 0.0f;
    for (std::size_t i = 0; i < y.size(); ++i) scale = std::max(scale, std::abs(ref[i]));
    for (std::size_t i = 0; i < y.size(); ++i) worst = std::max(worst, std::abs(y[i] - ref[i]));
    CAPTURE(s, worst, scale);
    CHECK(worst <= 1e-5f * scale);
    // A second workspace, and the first one reused, give the same bits.
    fast->run(x.data(), y2.data(), *ws2);
    CHECK(y2 == y);
    fast->run(x.data(), y2.data(), *ws);
    CHECK(y2 == y);
  }
}

// The lowered plan and the hand-written one it replaced give the same bits on random inputs.
void check_same_as_legacy(const Model& m, const InferencePlan& legacy, int samples = 8) {
  const auto plan = compile_inference(m);
  REQUIRE(plan->input_size() == legacy.input_size());
  REQUIRE(plan->output_size() == legacy.output_size());
  auto ws = plan->make_workspace();
  auto lws = legacy.make_workspace();
  Rng rng(7);
  std::vector<float> x(static_cast<std::size_t>(m.input_size()));
  std::vector<float> y(static_cast<std::size_t>(m.output_size())), ref(y.size());
  for (int s = 0; s < samples; ++s) {
    for (float& v : x) v = 2.0f * rng.uniform_float() - 0.5f;
    plan->run(x.data(), y.data(), *ws);
    legacy.run(x.data(), ref.data(), *lws);
    CAPTURE(s);
    CHECK(y == ref);
  }
}

}  // namespace

TEST_CASE("FCNN plan: every between combination at depths 1 to 3, against the graph and the old plan",
          "[models][inference]") {
  const std::size_t depth = GENERATE(1u, 2u, 3u);
  const int context = GENERATE(1, 2);
  const std::vector<Index> widths = {20, 33, 16};
  const std::vector<std::string> kinds = {"batchnorm", "dropout", "none"};
  std::size_t combos = 1;
  for (std::size_t i = 0; i < depth; ++i) combos *= kinds.size();
  for (std::size_t c = 0; c < combos; ++c) {
    std::vector<std::string> between;
    for (std::size_t i = 0, k = c; i < depth; ++i, k /= kinds.size()) between.push_back(kinds[k % kinds.size()]);
    const std::vector<Index> hidden(widths.begin(), widths.begin() + static_cast<std::ptrdiff_t>(depth));
    CAPTURE(depth, context, between);
    auto m = make_model({{"type", "fcnn"}, {"hidden", hidden}, {"between", between}, {"leaky_slope", 0.05}},
                        io_for("TIM", context), 11 + c);
    perturb(*m, 31 + c);
    check_plan_matches_graph(*m, 4);
    check_same_as_legacy(*m, *legacy::make_fcnn_plan(dynamic_cast<const Fcnn&>(*m)));
  }
}

TEST_CASE("Transformer plan gives the old plan's bits at contexts 1 and more",
          "[models][inference][transformer]") {
  const int context = GENERATE(1, 2, 5);
  const char* letters = GENERATE("TIM", "TIMRP");
  CAPTURE(context, letters);
  auto m = make_model({{"type", "transformer"}, {"d_model", 32}, {"heads", 4}, {"layers", 2}, {"ff", 48}},
                      io_for(letters, context), 12);
  perturb(*m, 24);
  m->eval();
  check_same_as_legacy(*m, *legacy::make_transformer_plan(dynamic_cast<const HandTransformer&>(*m)));
}

TEST_CASE("Transformer plan gives the old plan's bits: published sizes, synergy, no encoder layer",
          "[models][inference][transformer]") {
  const int context = GENERATE(1, 3);
  CAPTURE(context);
  std::vector<std::unique_ptr<Model>> models;
  models.push_back(make_model({{"type", "transformer"}}, io_for("TIM", context), 13));
  ModelIo io = io_for("TIM", context);
  io.outputs = 5;
  models.push_back(make_model({{"type", "transformer"}, {"d_model", 16}, {"heads", 2}, {"layers", 1},
                               {"ff", 24}, {"embed_hidden", 8}, {"head_hidden", 6}, {"synergy_outputs", 5}},
                              io, 14));
  models.push_back(make_model({{"type", "transformer"}, {"d_model", 16}, {"heads", 2}, {"layers", 0}},
                              io_for("TIM", context), 15));
  for (auto& m : models) {
    perturb(*m, 25);
    m->eval();
    check_plan_matches_graph(*m, 4);
    check_same_as_legacy(*m, *legacy::make_transformer_plan(dynamic_cast<const HandTransformer&>(*m)));
  }
}

namespace {
// A model with no lower_plan: y0 = x0^2 + x1^2, y1 = x2 + x3.
class Unlowered : public Model {
 public:
  Unlowered() : io_{4, 1, 2, {2}} {}
  std::string kind() const override { return "unlowered"; }
  nlohmann::json architecture() const override { return {{"type", "unlowered"}}; }
  const ModelIo& io() const override { return io_; }
  Tensor forward(const Tensor& x) override {
    Matrix y(x.rows(), 2);
    y.col(0) = x.value().leftCols(2).array().square().matrix().rowwise().sum();
    y.col(1) = x.value().rightCols(2).rowwise().sum();
    return Tensor(std::move(y));
  }

 private:
  ModelIo io_;
};
}  // namespace

TEST_CASE("A model without a lowering gets the generic plan", "[models][inference]") {
  Unlowered m;
  const auto plan = compile_inference(m);
  REQUIRE(plan->input_size() == 4);
  REQUIRE(plan->output_size() == 2);
  const std::vector<float> x = {1.0f, 2.0f, 3.0f, -5.0f};
  std::vector<float> y(2);
  plan->run(x.data(), y.data(), *plan->make_workspace());
  CHECK(y[0] == 5.0f);   // 1 + 4
  CHECK(y[1] == -2.0f);  // 3 - 5
}

TEST_CASE("FCNN plan equals the eval graph (BatchNorm folded, dropout gone)",
          "[models][inference]") {
  const int context = GENERATE(1, 3);
  const std::vector<std::string> between =
      GENERATE(std::vector<std::string>{"batchnorm", "dropout", "dropout", "batchnorm"},
               std::vector<std::string>{"none", "batchnorm", "batchnorm", "dropout"});
  CAPTURE(context, between);
  auto m = make_model({{"type", "fcnn"}, {"between", between}}, io_for("TIM", context), 5);
  perturb(*m, 17);
  check_plan_matches_graph(*m);
}

TEST_CASE("FCNN plan copies the weights: it outlives the model", "[models][inference]") {
  auto m = make_model({{"type", "fcnn"}}, io_for("TIM", 1), 5);
  perturb(*m, 3);
  m->eval();
  const auto graph = compile_generic_inference(*m);
  std::vector<float> x(4, 0.25f), ref(static_cast<std::size_t>(m->output_size())), y(ref.size());
  graph->run(x.data(), ref.data(), *graph->make_workspace());
  const auto plan = compile_inference(*m);
  m.reset();
  plan->run(x.data(), y.data(), *plan->make_workspace());
  for (std::size_t i = 0; i < y.size(); ++i) CHECK(y[i] == Approx(ref[i]).margin(1e-5));
}

TEST_CASE("Transformer plan at context 1 (Q/K skipped, out_proj folded into V) equals the full graph",
          "[models][inference][transformer]") {
  const char* letters = GENERATE("TIM", "TIMRP");
  CAPTURE(letters);
  auto m = make_model({{"type", "transformer"}}, io_for(letters, 1), 8);
  perturb(*m, 21);
  check_plan_matches_graph(*m);
}

TEST_CASE("Transformer plan for T > 1 (newest query only in the last layer) equals the full graph",
          "[models][inference][transformer]") {
  const int context = GENERATE(2, 3, 8);
  CAPTURE(context);
  auto m = make_model({{"type", "transformer"}}, io_for("TIM", context), 9);
  perturb(*m, 22);
  check_plan_matches_graph(*m, 8);
}

TEST_CASE("Transformer plan with a synergy layer and small sizes equals the graph",
          "[models][inference][transformer]") {
  const int context = GENERATE(1, 4);
  ModelIo io = io_for("TIM", context);
  io.outputs = 5;
  auto m = make_model({{"type", "transformer"}, {"d_model", 16}, {"heads", 2}, {"layers", 2},
                       {"ff", 24}, {"embed_hidden", 8}, {"head_hidden", 6}, {"synergy_outputs", 5}},
                      io, 4);
  perturb(*m, 23);
  check_plan_matches_graph(*m);
}
