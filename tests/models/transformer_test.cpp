#include <cmath>
#include <fstream>
#include <set>
#include <string>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "handretarget/core/errors.h"
#include "handretarget/core/ops/reduce.h"
#include "handretarget/models/model.h"
#include "handretarget/models/transformer.h"
#include "support/gradcheck.h"
#include "support/module_gradcheck.h"

using namespace handretarget;
using handretarget::testing::check_module_gradients;
using handretarget::testing::random_matrix;

namespace {
nlohmann::json load_fixture() {
  const std::string path =
      std::string(HANDRETARGET_SOURCE_DIR) + "/tests/models/fixtures/transformer_fixture.json";
  std::ifstream in(path);
  REQUIRE(in.good());
  return nlohmann::json::parse(in);
}

Matrix to_matrix(const nlohmann::json& rows) {
  Matrix m(static_cast<Index>(rows.size()), static_cast<Index>(rows.at(0).size()));
  for (Index r = 0; r < m.rows(); ++r)
    for (Index c = 0; c < m.cols(); ++c) m(r, c) = rows.at(r).at(c).get<float>();
  return m;
}

// Copies every fixture record into the parameter of the same name; each parameter must be set.
void load_parameters(Model& model, const nlohmann::json& params) {
  std::set<std::string> loaded;
  for (auto& [name, t] : model.named_parameters()) {
    INFO("parameter " << name);
    REQUIRE(params.contains(name));
    const auto& rec = params.at(name);
    REQUIRE(rec.at("shape").at(0).get<Index>() == t.rows());
    REQUIRE(rec.at("shape").at(1).get<Index>() == t.cols());
    const auto& data = rec.at("data");
    REQUIRE(static_cast<Index>(data.size()) == t.shape().numel());
    for (Index i = 0; i < t.shape().numel(); ++i) t.mutable_value().data()[i] = data[i].get<float>();
    loaded.insert(name);
  }
  CHECK(loaded.size() == params.size());
}

ModelIo io_for(std::vector<int> sizes, int context, Index outputs = 0) {
  ModelIo io;
  io.context = context;
  io.finger_sizes = sizes;
  Index total = 0;
  for (int s : sizes) total += s;
  io.outputs = outputs > 0 ? outputs : total;
  return io;
}

TransformerOptions tiny_options() {
  TransformerOptions o;
  o.d_model = 8;
  o.heads = 2;
  o.layers = 1;
  o.ff = 8;
  o.embed_hidden = 4;
  o.head_hidden = 4;
  return o;
}
}  // namespace

TEST_CASE("transformer options: JSON round trip, strict keys, validation", "[models][transformer]") {
  TransformerOptions o;
  o.d_model = 32;
  o.synergy_outputs = 5;
  const nlohmann::json j = o.to_json();
  CHECK(j.at("type") == "transformer");
  const TransformerOptions back = TransformerOptions::from_json(j, "model");
  CHECK(back.to_json() == j);
  const TransformerOptions defaults = TransformerOptions::from_json({{"type", "transformer"}}, "m");
  CHECK(defaults.d_model == 128);
  CHECK(defaults.heads == 4);
  CHECK(defaults.layers == 3);
  CHECK(defaults.ff == 512);
  CHECK(defaults.dropout == 0.1f);
  CHECK(defaults.embed_hidden == 64);
  CHECK(defaults.head_hidden == 64);
  CHECK(defaults.synergy_outputs == 0);
  CHECK_THROWS_WITH(TransformerOptions::from_json({{"type", "transformer"}, {"d_modle", 4}}, "model"),
                    Catch::Contains("d_modle"));
  CHECK_THROWS_WITH(TransformerOptions::from_json({{"heads", 3}}, "model"), Catch::Contains("heads"));
  CHECK_THROWS_AS(TransformerOptions::from_json({{"d_model", 7}, {"heads", 7}}, "model"), ConfigError);
  CHECK_THROWS_AS(TransformerOptions::from_json({{"dropout", 1.0}}, "model"), ConfigError);
  CHECK_THROWS_WITH(TransformerOptions::from_json({{"ff", "big"}}, "model"),
                    Catch::Contains("model.ff"));
}

TEST_CASE("make_model builds the transformer, io must agree with the heads", "[models][transformer]") {
  const ModelIo io = io_for({18, 13, 11}, 1);
  auto m = make_model({{"type", "transformer"}}, io, 0);
  CHECK(m->kind() == "transformer");
  // torch's HandTransformer(4, [18, 13, 11]) (the published 3-finger model) has 631210 parameters.
  CHECK(m->parameter_count() == 631210);
  CHECK_THROWS_WITH(make_model({{"type", "rnn"}}, io, 0),
                    Catch::Contains("fcnn") && Catch::Contains("transformer"));
  CHECK_THROWS_AS(make_model({{"type", "transformer"}}, io_for({18, 13, 11}, 1, 40), 0),
                  ConfigError);
  // With a synergy layer io.outputs is the number of components.
  auto syn = make_model({{"type", "transformer"}, {"synergy_outputs", 6}}, io_for({18, 13, 11}, 1, 6), 0);
  CHECK(syn->output_size() == 6);
  CHECK_THROWS_AS(make_model({{"type", "transformer"}, {"synergy_outputs", 6}}, io, 0), ConfigError);
  ModelIo no_heads = io;
  no_heads.finger_sizes.clear();
  CHECK_THROWS_AS(make_model({{"type", "transformer"}}, no_heads, 0), ConfigError);
  // Rebuilt from its architecture record with the same names and shapes.
  auto again = model_from_architecture(m->architecture());
  CHECK(again->kind() == "transformer");
  const auto a = m->named_parameters(), b = again->named_parameters();
  REQUIRE(a.size() == b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    CHECK(a[i].first == b[i].first);
    CHECK(a[i].second.shape() == b[i].second.shape());
  }
  CHECK_THROWS_AS(m->forward(Tensor(Matrix::Zero(2, 8))), ShapeError);
}

TEST_CASE("sinusoidal positions: sin on even, cos on odd columns", "[models][transformer]") {
  const Matrix pe = sinusoidal_positions(3, 4);
  CHECK(pe.row(0) == (RowVector(4) << 0, 1, 0, 1).finished());
  CHECK(pe(2, 0) == Approx(std::sin(2.0)));
  CHECK(pe(2, 1) == Approx(std::cos(2.0)));
  CHECK(pe(1, 2) == Approx(std::sin(1.0 / 100.0)));  // 10000^(2/4) = 100
  CHECK(pe(1, 3) == Approx(std::cos(1.0 / 100.0)));
}

TEST_CASE("transformer forward matches PyTorch at T = 1 and T = 3 (fixture)",
          "[models][transformer]") {
  const nlohmann::json fx = load_fixture();
  const std::vector<int> sizes = fx.at("finger_sizes").get<std::vector<int>>();
  nlohmann::json synergy_options = fx.at("options");
  synergy_options["synergy_outputs"] = fx.at("synergy_outputs");
  nlohmann::json synergy_params = fx.at("parameters");
  synergy_params.update(fx.at("synergy_parameters"));
  for (const auto& c : fx.at("cases")) {
    const int context = c.at("context").get<int>();
    INFO("context " << context);
    const Matrix x = to_matrix(c.at("input"));

    auto plain = make_model(fx.at("options"), io_for(sizes, context), 1);
    load_parameters(*plain, fx.at("parameters"));
    plain->eval();
    const Matrix y = plain->forward(Tensor(x)).value();
    const Matrix expect = to_matrix(c.at("output"));
    REQUIRE(y.rows() == expect.rows());
    REQUIRE(y.cols() == expect.cols());
    const double err = (y - expect).cwiseAbs().maxCoeff();
    CAPTURE(err);
    CHECK(err < 1e-5);

    const Index k = fx.at("synergy_outputs").get<Index>();
    auto syn = make_model(synergy_options, io_for(sizes, context, k), 1);
    load_parameters(*syn, synergy_params);
    syn->eval();
    const Matrix ys = syn->forward(Tensor(x)).value();
    const Matrix expect_s = to_matrix(c.at("output_synergy"));
    REQUIRE(ys.cols() == expect_s.cols());
    const double err_s = (ys - expect_s).cwiseAbs().maxCoeff();
    CAPTURE(err_s);
    CHECK(err_s < 1e-5);
  }
}

TEST_CASE("transformer at T = 1 ignores the query and key projections", "[models][transformer]") {
  HandTransformer model(tiny_options(), io_for({3, 2}, 1), 5);
  model.eval();
  Rng rng(31);
  const Tensor x(random_matrix(4, 4, rng, 0, 1));
  const Matrix before = model.forward(x).value();
  for (const auto& [name, t] : model.named_parameters()) {
    const bool qk = name.ends_with(".wq") || name.ends_with(".wk") || name.ends_with(".bq") ||
                    name.ends_with(".bk");
    if (qk) t.mutable_value() = random_matrix(t.rows(), t.cols(), rng, -3, 3);
  }
  CHECK(model.forward(x).value() == before);
  // A value projection does matter.
  model.layers()[0]->self_attn().wv().mutable_value().array() += 0.5f;
  CHECK(!model.forward(x).value().isApprox(before, 1e-3f));
}

TEST_CASE("transformer gradients at T = 3, eval and train with dropout 0",
          "[models][grad][transformer]") {
  for (bool training : {false, true}) {
    TransformerOptions o = tiny_options();
    o.dropout = training ? 0.0f : 0.1f;
    o.synergy_outputs = 2;
    HandTransformer model(o, io_for({2, 1}, 3, 2), 6);
    Rng rng(32);
    for (const auto& [name, t] : model.named_parameters()) {
      t.mutable_value() = random_matrix(t.rows(), t.cols(), rng, -0.5, 0.5);
    }
    model.train(training);
    Tensor x(random_matrix(2, 12, rng, 0, 1));
    check_module_gradients(model, [&] { return model.forward(x); }, {{"x", x}});
  }
}

TEST_CASE("transformer: eval deterministic, training dropout random, SGD lowers the loss",
          "[models][transformer]") {
  TransformerOptions o;
  o.d_model = 16;
  o.heads = 2;
  o.layers = 1;
  o.ff = 32;
  o.embed_hidden = 8;
  o.head_hidden = 8;
  HandTransformer model(o, io_for({2, 1}, 2), 7);
  Rng rng(33);
  // Synthetic targets: smooth functions of the newest and the previous frame.
  const Index n = 32;
  const Matrix x = random_matrix(n, 8, rng, 0, 1);
  Matrix y(n, 3);
  for (Index i = 0; i < n; ++i) {
    y(i, 0) = std::sin(3.0f * x(i, 4)) + x(i, 5);
    y(i, 1) = x(i, 6) - x(i, 2);
    y(i, 2) = x(i, 7) * x(i, 4);
  }
  const Tensor xt(x), yt(y);

  model.eval();
  const Matrix e1 = model.forward(xt).value();
  CHECK(model.forward(xt).value() == e1);
  model.train();
  CHECK(model.forward(xt).value() != model.forward(xt).value());

  auto eval_loss = [&] {
    model.eval();
    NoGradGuard guard;
    return mse(model.forward(xt), yt).item();
  };
  const float initial = eval_loss();
  const float lr = 0.05f;
  for (int step = 0; step < 300; ++step) {
    model.train();
    model.zero_grad();
    mse(model.forward(xt), yt).backward();
    for (const Tensor& p : model.parameters()) p.mutable_value() -= lr * p.grad();
  }
  const float final_loss = eval_loss();
  CAPTURE(initial, final_loss);
  CHECK(std::isfinite(final_loss));
  CHECK(final_loss < 0.3f * initial);
}
