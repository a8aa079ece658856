// make_model and model_from_architecture: the registry of architectures, the size limits
// checked before anything is allocated, and allocation failures turned into one clear line.
#include <catch2/catch.hpp>

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "handretarget/core/errors.h"
#include "handretarget/data/encoding.h"
#include "handretarget/models/fcnn.h"
#include "handretarget/models/model.h"
#include "handretarget/models/transformer.h"
#include "support/memory_limit.h"

using namespace handretarget;
using Json = nlohmann::json;

namespace {
ModelIo io_42() {
  ModelIo io;
  io.outputs = 42;  // 27 angles in euler-sincos, 3 fingers
  io.finger_sizes = {18, 13, 11};
  return io;
}
}  // namespace

TEST_CASE("model registry: types by name, unknown types and keys named", "[models]") {
  const ModelIo io = io_42();
  CHECK(make_model({{"type", "fcnn"}}, io, 0)->kind() == "fcnn");
  CHECK(make_model(Json::object(), io, 0)->kind() == "fcnn");  // the default type
  CHECK(make_model({{"type", "transformer"}}, io, 0)->kind() == "transformer");
  CHECK_THROWS_WITH(make_model({{"type", "rnn"}}, io, 0), Catch::Contains("model.type") && Catch::Contains("'rnn'"));
  CHECK_THROWS_WITH(make_model({{"type", "fcnn"}, {"hiden", {8}}}, io, 0), Catch::Contains("'hiden'"));
  CHECK_THROWS_AS(make_model(Json::array(), io, 0), ConfigError);
}

TEST_CASE("model registry: the architecture record rebuilds the same names and shapes", "[models]") {
  const ModelIo io = io_42();
  for (const Json& options : {Json{{"type", "fcnn"}, {"hidden", {16, 8}}, {"between", {"batchnorm", "none"}}},
                              Json{{"type", "transformer"}, {"d_model", 8}, {"heads", 2}, {"layers", 1}}}) {
    const auto m = make_model(options, io, 3);
    const auto again = model_from_architecture(m->architecture());
    CHECK(again->architecture() == m->architecture());
    auto a = m->named_state(), b = again->named_state();
    REQUIRE(a.size() == b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      CHECK(a[i].first == b[i].first);
      CHECK(a[i].second->rows() == b[i].second->rows());
      CHECK(a[i].second->cols() == b[i].second->cols());
    }
  }
  Json bad_io = make_model({{"type", "fcnn"}}, io, 0)->architecture();
  bad_io["io"]["context"] = 2.5;
  CHECK_THROWS_WITH(model_from_architecture(bad_io), Catch::Contains("architecture.io.context"));
  bad_io["io"]["context"] = 257;
  CHECK_THROWS_WITH(model_from_architecture(bad_io), Catch::Contains("1..256"));
  CHECK_THROWS_AS(model_from_architecture({{"type", "fcnn"}}), ConfigError);
}

namespace {
// The names of a model's parameters that start with one of the prefixes, in registration order.
std::vector<std::string> parameters_named(const Model& m, const std::vector<std::string>& prefixes) {
  std::vector<std::string> out;
  for (const auto& [name, t] : m.named_parameters()) {
    for (const auto& p : prefixes) {
      if (name.rfind(p, 0) == 0) out.push_back(name);
    }
  }
  return out;
}
std::vector<std::string> head_names(const Model& m) {
  std::vector<std::string> out;
  for (const auto& [name, t] : m.named_head_parameters()) out.push_back(name);
  return out;
}
}  // namespace

TEST_CASE("every architecture registers its output layers as heads", "[models]") {
  const ModelIo io = io_42();
  const auto fcnn = make_model({{"type", "fcnn"}, {"hidden", {16, 8}}, {"between", {"batchnorm", "none"}}}, io, 3);
  CHECK(head_names(*fcnn) == std::vector<std::string>{"out.weight", "out.bias"});
  const auto tr = make_model({{"type", "transformer"}, {"d_model", 8}, {"heads", 2}, {"layers", 1}}, io, 3);
  CHECK(head_names(*tr).size() == 12);  // 3 fingers x mlp.0, mlp.2 x weight, bias
  CHECK(head_names(*tr) == parameters_named(*tr, {"heads."}));
  ModelIo k = io;
  k.outputs = 5;
  const auto syn =
      make_model({{"type", "transformer"}, {"d_model", 8}, {"heads", 2}, {"layers", 1}, {"synergy_outputs", 5}}, k, 3);
  CHECK(head_names(*syn) == parameters_named(*syn, {"heads.", "synergy."}));
  CHECK(head_names(*syn).size() == 14);
}

TEST_CASE("parameter counts agree with the built models and the published figures", "[models]") {
  const ModelIo io = io_42();
  // The published FCNN for 42 targets: 4*512+512, BatchNorm 2*512, 512*256+256, 256*128+128,
  // 128*64+64, BatchNorm 2*64, 64*42+42 = 2560+1024+131328+32896+8256+128+2730.
  CHECK(parameter_count(FcnnOptions{}, io) == 178922.0);
  CHECK(make_model({{"type", "fcnn"}}, io, 0)->parameter_count() == 178922);
  // torch's HandTransformer(4, [18, 13, 11]) has 631210 parameters.
  CHECK(parameter_count(TransformerOptions{}, io) == 631210.0);
  ModelIo ctx = io;
  ctx.context = 3;
  for (const Json& o : {Json{{"type", "fcnn"}, {"hidden", {7, 5, 3}}, {"between", {"dropout", "batchnorm", "none"}}},
                        Json{{"type", "transformer"}, {"d_model", 12}, {"heads", 3}, {"layers", 2}, {"ff", 10},
                             {"embed_hidden", 5}, {"head_hidden", 6}, {"synergy_outputs", 7}}}) {
    ModelIo use = ctx;
    if (o.contains("synergy_outputs")) use.outputs = 7;
    const auto m = make_model(o, use, 1);
    const double counted = o["type"] == "fcnn" ? parameter_count(FcnnOptions::from_json(o, "m"), use)
                                               : parameter_count(TransformerOptions::from_json(o, "m"), use);
    CHECK(counted == double(m->parameter_count()));
  }
}

TEST_CASE("the registry's parameter count equals the built model's over the model matrix", "[models]") {
  // The architectures and encodings of the cross-runtime model matrix (tests/unity/runtime_test.sh):
  // fingers, encoding, context, pca-output components (0: none), extra options.
  struct Row {
    const char* fingers;
    const char* encoding;
    int context;
    int components;
    Json model;
  };
  const Json small = {{"type", "transformer"}, {"d_model", 64}, {"layers", 2},       {"ff", 128},
                      {"embed_hidden", 32},       {"head_hidden", 32}};
  const std::vector<Row> rows = {
      {"TIMRP", "euler-sincos", 1, 0, {{"type", "fcnn"}}},
      {"TIM", "euler-sincos", 4, 0, {{"type", "fcnn"}}},
      {"TIMRP", "rot6d", 1, 0, {{"type", "fcnn"}}},
      {"TIM", "quat", 4, 0, {{"type", "fcnn"}}},
      {"TIMRP", "euler-sincos", 1, 10, {{"type", "fcnn"}}},
      {"TIMRP", "euler-raw", 1, 0, {{"type", "fcnn"}}},
      {"TIMRP", "euler-sincos", 2, 0,
       {{"type", "fcnn"}, {"hidden", {40, 24, 17}}, {"between", {"none", "batchnorm", "dropout"}}, {"leaky_slope", 0.2}}},
      {"TIMRP", "euler-sincos", 1, 0, {{"type", "transformer"}}},
      {"TIM", "rot6d", 1, 0, small},
      {"TIMRP", "rot6d", 4, 0, {{"type", "transformer"}}},
      {"TIM", "quat", 4, 0,
       {{"type", "transformer"}, {"d_model", 48}, {"heads", 3}, {"layers", 2}, {"ff", 72}, {"embed_hidden", 20},
        {"head_hidden", 24}}},
      {"TIMRP", "euler-sincos", 1, 10, {{"type", "transformer"}}},
      {"TIM", "euler-raw", 4, 0,
       {{"type", "transformer"}, {"d_model", 24}, {"heads", 2}, {"layers", 1}, {"ff", 40}, {"embed_hidden", 12},
        {"head_hidden", 10}}},
      {"TIMRP", "euler-sincos", 3, 0,
       {{"type", "transformer"}, {"d_model", 32}, {"layers", 0}, {"embed_hidden", 16}, {"head_hidden", 16}}},
  };
  for (const Row& r : rows) {
    const auto encoding = make_encoding(HandLayout::from_letters(r.fingers), {{"name", r.encoding}});
    ModelIo io;
    io.context = r.context;
    io.finger_sizes = encoding->finger_sizes();
    io.outputs = r.components > 0 ? r.components : encoding->n_encoded();
    Json options = r.model;
    if (r.components > 0 && options["type"] == "transformer") options["synergy_outputs"] = r.components;
    INFO(options.dump() << " " << r.fingers << " " << r.encoding << " context " << r.context);
    CHECK(model_parameter_count(options, io) == double(make_model(options, io, 2)->parameter_count()));
  }
  CHECK_THROWS_WITH(model_parameter_count({{"type", "rnn"}}, io_42()), Catch::Contains("'rnn'"));
}

TEST_CASE("model sizes: out-of-range widths and over-budget models fail before allocating", "[models]") {
  const ModelIo io = io_42();
  // Unchecked, this width ends in a bare std::bad_alloc.
  CHECK_THROWS_WITH(make_model({{"type", "fcnn"}, {"hidden", {100000000}}, {"between", {"none"}}}, io, 0),
                    Catch::Contains("model.hidden") && Catch::Contains("each in 1..65536"));
  // Within the width limit but 4.3 billion parameters: refused by the count, nothing allocated.
  CHECK_THROWS_WITH(
      make_model({{"type", "fcnn"}, {"hidden", {65536, 65536}}, {"between", {"none", "none"}}}, io, 0),
      Catch::Contains("model.hidden: a fcnn of these sizes has 4,298,113,066 parameters") &&
          Catch::Contains("more than the limit of 268,435,456"));
  CHECK_THROWS_WITH(make_model({{"type", "transformer"}, {"d_model", 16384}, {"layers", 8}}, io, 0),
                    Catch::Contains("transformer of these sizes") && Catch::Contains("limit"));
  CHECK_THROWS_WITH(make_model({{"type", "transformer"}, {"layers", 257}}, io, 0), Catch::Contains("model.layers"));
  CHECK_THROWS_WITH(make_model({{"type", "fcnn"}, {"leaky_slope", 1e308}}, io, 0), Catch::Contains("model.leaky_slope"));
}

TEST_CASE("model sizes: a failed allocation below the budget is one ConfigError naming the size", "[models]") {
  if (!handretarget::testing::kCanLimitMemory) {
    WARN("SKIPPED: address-space limits do not work in this build (sanitizers) or on this system");
    return;
  }
  // 8192 x 8192 weights are 268 MB; the child may allocate only 64 MB more than it holds.
  const std::string what = handretarget::testing::outcome_with_memory_limit(64L << 20, [] {
    make_model({{"type", "fcnn"}, {"hidden", {8192, 8192}}, {"between", {"none", "none"}}}, io_42(), 0);
  });
  CHECK_THAT(what, Catch::StartsWith("model.hidden: not enough memory to build it: a fcnn of these sizes has 67,") &&
                       Catch::Contains("(270 MB of float32 weights)"));
}
