// The model loader refuses files whose values make replies NaN or Inf: every header number
// prediction reads must be finite in float32, BatchNorm running variances >= 0.
// The files are crafted by loading a trained model's file, altering its header or tensors and
// writing it again with the library's own container writer (so the checksums are right).
#include <algorithm>
#include <functional>
#include <map>
#include <limits>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "handretarget/core/errors.h"
#include "handretarget/data/synthetic.h"
#include "handretarget/io/model_file.h"
#include "handretarget/io/trained_model.h"
#include "handretarget/train/config.h"
#include "handretarget/train/trainer.h"

using namespace handretarget;

namespace {

using Edit = std::function<void(nlohmann::json& header, std::vector<NamedMatrix>& tensors)>;

// A tiny model of the given "model" / "encoding" / "synergy" config, trained for one epoch.
const std::string& model_bytes(const std::string& which) {
  static std::map<std::string, std::string> cache;
  if (auto it = cache.find(which); it != cache.end()) return it->second;
  nlohmann::json cfg = {{"model", {{"type", "fcnn"}, {"hidden", {8, 8}}, {"between", {"batchnorm", "none"}}}},
                        {"training", {{"epochs", 1}, {"batch_size", 64}, {"seed", 1}}}};
  if (which == "quat") cfg["encoding"] = {{"name", "quat"}};
  if (which == "pca-output") cfg["synergy"] = {{"mode", "pca-output"}, {"components", 5}};
  if (which == "transformer") {
    cfg["model"] = {{"type", "transformer"}, {"d_model", 8}, {"heads", 2}, {"layers", 1}, {"ff", 8},
                    {"embed_hidden", 8}, {"head_hidden", 8}};
  }
  SynthOptions so;
  so.fingers = 3;
  so.rows = 300;
  so.seed = 5;
  const TrainResult r = train_model(TrainConfig::from_json(cfg, which), {synthesize(so)}, {}, TrainOptions{});
  return cache.emplace(which, serialize_trained_model(r.model)).first->second;
}

std::string altered(const std::string& bytes, const Edit& edit) {
  ParsedModelFile f = parse_model_file(bytes, "fixture");
  edit(f.header, f.tensors);
  return serialize_model_file(f.header, f.tensors);
}

Matrix& tensor(std::vector<NamedMatrix>& tensors, const std::string& name) {
  for (NamedMatrix& t : tensors) {
    if (t.name == name) return t.value;
  }
  FAIL("no tensor " << name);
  throw std::logic_error("unreachable");
}

}  // namespace

TEST_CASE("the untouched crafted models load", "[io][model-file][values]") {
  for (const char* which : {"fcnn", "quat", "pca-output", "transformer"}) {
    INFO(which);
    CHECK_NOTHROW(parse_trained_model(altered(model_bytes(which), [](auto&, auto&) {}), "ok.hrm"));
  }
}

TEST_CASE("the synergy mode is a type in memory and its name on disk", "[io][model-file][values]") {
  const TrainedModel pca = parse_trained_model(altered(model_bytes("pca-output"), [](auto&, auto&) {}), "pca.hrm");
  CHECK(pca.synergy_mode == SynergyMode::kPcaOutput);
  CHECK(pca.outputs_are_components());
  CHECK(parse_trained_model(serialize_trained_model(pca), "again.hrm").synergy_mode == SynergyMode::kPcaOutput);
  CHECK(parse_trained_model(altered(model_bytes("fcnn"), [](auto&, auto&) {}), "f.hrm").synergy_mode == SynergyMode::kNone);
  CHECK_THROWS_WITH(
      parse_trained_model(altered(model_bytes("pca-output"), [](auto& h, auto&) { h["synergy"]["mode"] = "pca-outputs"; }),
                          "m.hrm"),
      Catch::Contains("header.synergy.mode") && Catch::Contains("\"pca-outputs\"") &&
          Catch::Contains("none, pca-output, pca-loss, ae-latent"));
}

TEST_CASE("a negative BatchNorm running variance is refused, naming the tensor and the value",
          "[io][model-file][values]") {
  // Eval BatchNorm computes 1/sqrt(var + 1e-5): NaN for every input once var < -1e-5.
  const std::string bad = altered(model_bytes("fcnn"), [](auto&, auto& t) { tensor(t, "bn0.running_var")(0, 3) = -0.5f; });
  CHECK_THROWS_AS(parse_trained_model(bad, "neg-var.hrm"), ParseError);
  CHECK_THROWS_WITH(parse_trained_model(bad, "neg-var.hrm"), Catch::Contains("neg-var.hrm") &&
                                                                 Catch::Contains("bn0.running_var") &&
                                                                 Catch::Contains("-0.5") && Catch::Contains(">= 0"));
  // Zero is a legal variance (a constant feature): eps keeps it finite.
  CHECK_NOTHROW(parse_trained_model(
      altered(model_bytes("fcnn"), [](auto&, auto& t) { tensor(t, "bn0.running_var").setZero(); }), "zero-var.hrm"));
}

TEST_CASE("header numbers beyond float32's range are refused, naming the field and the value",
          "[io][model-file][values]") {
  struct Case {
    const char* model;
    const char* field;  // as the message names it
    Edit edit;
  };
  const std::vector<Case> cases = {
      // 1e308 is finite in double; the scaler's float result (z * scale + mean) is Inf.
      {"fcnn", "header.scaler.mean[0]", [](auto& h, auto&) { h["scaler"]["mean"][0] = 1e308; }},
      {"fcnn", "header.scaler.scale[2]", [](auto& h, auto&) { h["scaler"]["scale"][2] = 1e300; }},
      // read as a float: 1e308 becomes Inf, and LeakyReLU multiplies every negative input by it.
      {"fcnn", "header.architecture.leaky_slope", [](auto& h, auto&) { h["architecture"]["leaky_slope"] = 1e308; }},
      {"fcnn", "header.architecture.dropout", [](auto& h, auto&) { h["architecture"]["dropout"] = -1e300; }},
      {"fcnn", "header.preprocessing.zscore_threshold",
       [](auto& h, auto&) { h["preprocessing"]["zscore_threshold"] = 3.5e38; }},
      {"quat", "header.encoding.reference[1][2]", [](auto& h, auto&) { h["encoding"]["reference"][1][2] = 1e39; }},
      {"pca-output", "header.synergy.pca.mean[4]", [](auto& h, auto&) { h["synergy"]["pca"]["mean"][4] = -1e300; }},
      {"pca-output", "header.synergy.pca.components[7]",
       [](auto& h, auto&) { h["synergy"]["pca"]["components"][7] = 1e40; }},
      {"transformer", "header.architecture.dropout", [](auto& h, auto&) { h["architecture"]["dropout"] = 1e300; }},
  };
  for (const Case& c : cases) {
    INFO(c.model << ": " << c.field);
    const std::string bad = altered(model_bytes(c.model), c.edit);
    CHECK_THROWS_AS(parse_trained_model(bad, "big.hrm"), ParseError);
    CHECK_THROWS_WITH(parse_trained_model(bad, "big.hrm"),
                      Catch::Contains("big.hrm") && Catch::Contains(c.field) && Catch::Contains("float32"));
  }
  // The largest float itself is in range (whatever it does to the replies: the predictor
  // guards those); the message quotes the value.
  CHECK_NOTHROW(parse_trained_model(
      altered(model_bytes("fcnn"), [](auto& h, auto&) { h["preprocessing"]["zscore_threshold"] = 3.4028234663852886e38; }),
      "max.hrm"));
  CHECK_THROWS_WITH(
      parse_trained_model(altered(model_bytes("fcnn"), [](auto& h, auto&) { h["scaler"]["mean"][0] = 1e308; }), "m"),
      Catch::Contains("1e+308"));
}

TEST_CASE("a scaler scale that is 0 in float32 is refused", "[io][model-file][values]") {
  // Positive in double, so StandardScaler accepts it; transform_row divides by it.
  const std::string bad = altered(model_bytes("fcnn"), [](auto& h, auto&) { h["scaler"]["scale"][1] = 1e-50; });
  CHECK_THROWS_WITH(parse_trained_model(bad, "tiny.hrm"),
                    Catch::Contains("tiny.hrm") && Catch::Contains("header.scaler.scale[1]") && Catch::Contains("1e-50"));
}

TEST_CASE("huge but finite weights pass the loader (the predictor guards their replies)", "[io][model-file][values]") {
  // 3e38 is a finite float: no per-value check can tell it from a legal weight, but products
  // with it overflow. tests/serve/predictor_test.cpp shows the replies stay finite.
  const std::string big =
      altered(model_bytes("fcnn"), [](auto&, auto& t) { tensor(t, "fc0.weight").setConstant(3e38f); });
  CHECK_NOTHROW(parse_trained_model(big, "big-weights.hrm"));
}

TEST_CASE("preprocessing.context must equal architecture.io.context", "[io][model-file][values]") {
  const std::string bad = altered(model_bytes("fcnn"), [](auto& h, auto&) { h["preprocessing"]["context"] = 3; });
  CHECK_THROWS_AS(parse_trained_model(bad, "ctx.hrm"), ParseError);
  CHECK_THROWS_WITH(parse_trained_model(bad, "ctx.hrm"),
                    Catch::Contains("ctx.hrm") && Catch::Contains("header.preprocessing.context is 3") &&
                        Catch::Contains("header.architecture.io.context is 1"));
  const std::string text =
      altered(model_bytes("fcnn"), [](auto& h, auto&) { h["preprocessing"]["context"] = "1"; });
  CHECK_THROWS_WITH(parse_trained_model(text, "ctx.hrm"), Catch::Contains("header.preprocessing.context is \"1\""));
}

TEST_CASE("tensors must match the architecture exactly, and sizes must agree", "[io][model-file][values]") {
  struct Case {
    const char* what;  // in the message
    Edit edit;
  };
  const std::vector<Case> cases = {
      {"missing tensor 'fc1.bias'",
       [](auto&, auto& t) { t.erase(std::find_if(t.begin(), t.end(), [](const NamedMatrix& m) { return m.name == "fc1.bias"; })); }},
      {"tensor 'fc9.weight' is not part of the fcnn architecture", [](auto&, auto& t) { t.push_back({"fc9.weight", Matrix::Zero(1, 1)}); }},
      {"tensor 'fc0.bias' appears twice", [](auto&, auto& t) { t.push_back({"fc0.bias", tensor(t, "fc0.bias")}); }},
      {"tensor 'fc0.weight' is [8,3], the architecture expects [8,4]",
       [](auto&, auto& t) { tensor(t, "fc0.weight") = Matrix::Zero(8, 3); }},
      {"scaler has 41 columns, the encoding has 42", [](auto& h, auto&) {
         h["scaler"]["mean"].erase(0);
         h["scaler"]["scale"].erase(0);
       }},
      {"the model has 41 outputs, the encoding expects 42",
       [](auto& h, auto&) { h["architecture"]["io"]["outputs"] = 41; }},
  };
  for (const Case& c : cases) {
    INFO(c.what);
    CHECK_THROWS_WITH(parse_trained_model(altered(model_bytes("fcnn"), c.edit), "t.hrm"),
                      Catch::Contains("t.hrm") && Catch::Contains(c.what));
  }
}

TEST_CASE("a header value of a megabyte is echoed as a short excerpt with its size", "[io][model-file][values]") {
  const std::string mb(1 << 20, 'x');
  const nlohmann::json big_array = nlohmann::json::array({mb});
  const std::vector<std::pair<const char*, Edit>> cases = {
      {"format", [&](auto& h, auto&) { h["format"] = mb; }},
      {"synergy.mode", [&](auto& h, auto&) { h["synergy"]["mode"] = mb; }},
      {"encoding name", [&](auto& h, auto&) { h["encoding"]["name"] = mb; }},
      {"encoding key", [&](auto& h, auto&) { h["encoding"][mb] = 1; }},
      {"layout letters", [&](auto& h, auto&) { h["layout"]["letters"] = mb; }},
      {"layout n_angles", [&](auto& h, auto&) { h["layout"]["n_angles"] = big_array; }},
      {"scaler type", [&](auto& h, auto&) { h["scaler"]["type"] = mb; }},
      {"scaler mean", [&](auto& h, auto&) { h["scaler"]["mean"][0] = mb; }},
      {"preprocessing.context", [&](auto& h, auto&) { h["preprocessing"]["context"] = big_array; }},
      {"architecture type", [&](auto& h, auto&) { h["architecture"]["type"] = mb; }},
      {"architecture between", [&](auto& h, auto&) { h["architecture"]["between"][0] = mb; }},
  };
  for (const auto& [what, edit] : cases) {
    INFO(what);
    std::string message = "(accepted)";
    try {
      parse_trained_model(altered(model_bytes("fcnn"), edit), "big.hrm");
    } catch (const std::exception& e) {
      message = e.what();
    }
    INFO(message.substr(0, 300));
    CHECK_THAT(message, Catch::StartsWith("big.hrm"));
    CHECK(message.size() < 400);
    CHECK_THAT(message, Catch::Contains("bytes)"));
  }
}
