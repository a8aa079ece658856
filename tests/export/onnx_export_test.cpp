// The ONNX export's structure and its file handling. The numbers (parity with the predictor on
// every row, through ONNX Runtime) are checked by tests/onnx (ctest onnx.*), which needs node.
#include <catch2/catch.hpp>

#include <filesystem>
#include <set>
#include <string>

#include "handretarget/core/errors.h"
#include "handretarget/data/synthetic.h"
#include "handretarget/export/onnx_export.h"
#include "handretarget/io/atomic_file.h"
#include "handretarget/io/sha256.h"
#include "handretarget/train/config.h"
#include "handretarget/train/trainer.h"
#include "../serve/serve_test_util.h"

using namespace handretarget;
namespace fs = std::filesystem;

namespace {

TrainedModel train_small(const nlohmann::json& model, const std::string& encoding, int context,
                         const nlohmann::json& synergy = nullptr) {
  SynthOptions so;
  so.fingers = 3;
  so.rows = 400;
  so.seed = 11;
  nlohmann::json cfg = {{"model", model},
                        {"encoding", {{"name", encoding}}},
                        {"data", {{"context", context}}},
                        {"training", {{"epochs", 1}, {"batch_size", 64}, {"seed", 3}}}};
  if (!synergy.is_null()) cfg["synergy"] = synergy;
  TrainResult r = train_model(TrainConfig::from_json(cfg, "onnx-export-test"), {synthesize(so)}, {}, TrainOptions{});
  return std::move(r.model);
}

const nlohmann::json kTinyTransformer = {{"type", "transformer"}, {"d_model", 8}, {"heads", 2}, {"layers", 1},
                                         {"ff", 16}, {"embed_hidden", 8}, {"head_hidden", 8}};

// The operators of Unity Sentis's import table that the exporter may use (docs/onnx.md).
const std::set<std::string> kSentisOps = {"Abs", "Add", "And", "Atan", "Cast", "Ceil", "Clip", "Concat", "Cos",
                                          "Div", "Erf", "Flatten", "Gather", "Greater", "Identity", "IsInf",
                                          "IsNaN", "LeakyRelu", "Less", "MatMul", "Max", "Min", "Mul", "Neg",
                                          "Not", "Or", "ReduceMean", "Reshape", "Sin", "Softmax", "Sqrt", "Sub",
                                          "Transpose", "Where"};

bool contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

}  // namespace

TEST_CASE("ONNX export: every model kind lowers to the Sentis operator set", "[export][onnx]") {
  struct Case {
    const char* name;
    nlohmann::json model;
    const char* encoding;
    int context;
    nlohmann::json synergy;
  };
  const nlohmann::json fcnn = {{"type", "fcnn"}, {"hidden", {8, 8}}, {"between", {"batchnorm", "dropout"}}};
  const Case cases[] = {
      {"fcnn sincos", fcnn, "euler-sincos", 1, nullptr},
      {"fcnn rot6d context 3", fcnn, "rot6d", 3, nullptr},
      {"fcnn pca-output", fcnn, "euler-raw", 1, {{"mode", "pca-output"}, {"components", 4}}},
      {"transformer quat context 2", kTinyTransformer, "quat", 2, nullptr},
      {"transformer pca-loss", kTinyTransformer, "euler-sincos", 1, {{"mode", "pca-loss"}, {"components", 4}}},
  };
  for (const Case& c : cases) {
    SECTION(c.name) {
      const TrainedModel m = train_small(c.model, c.encoding, c.context, c.synergy);
      const OnnxExport e = export_onnx(m, {"m.hrm", "abc", 1});
      CHECK(e.opset == kDefaultOnnxOpset);
      CHECK(e.lowest_opset == 11);
      CHECK(e.highest_opset == 17);
      for (const auto& [op, n] : e.operators) {
        INFO(op);
        CHECK(kSentisOps.count(op) == 1);
      }
      // The input policy and both outputs are there; the Transformer's LayerNorm is primitives.
      CHECK(e.operators.count("IsNaN") == 1);
      CHECK(e.operators.count("Clip") == 1);
      CHECK(e.operators.count("LayerNormalization") == 0);
      if (m.model->kind() == "transformer") CHECK(e.operators.at("ReduceMean") >= 2);
      if (c.context > 1 && m.model->kind() == "transformer") CHECK(e.operators.count("Softmax") == 1);
      for (const char* s : {"glove", "angles", "rotations", "model_sha256", "abc", "layout", "TIM"}) {
        INFO(s);
        CHECK(contains(e.bytes, s));
      }
      // pca-output models carry the PCA: its components are an initializer.
      CHECK(contains(e.bytes, "pca_inverse/components") == m.outputs_are_components());
    }
  }
}

TEST_CASE("ONNX export: the file command refuses to overwrite the model and writes atomically", "[export][onnx]") {
  const fs::path dir = test::serve_temp_dir() / "onnx-export";
  fs::create_directories(dir);
  const std::string model = (dir / "m.hrm").string();
  save_trained_model(model, train_small({{"type", "fcnn"}, {"hidden", {8}}, {"between", {"none"}}}, "euler-sincos", 1));
  const std::string model_bytes = read_file(model);

  SECTION("a good export: a complete file, no .tmp left, the model's SHA-256 in the metadata") {
    const std::string out = (dir / "m.onnx").string();
    const OnnxExport e = export_onnx_file(model, out);
    CHECK(read_file(out) == e.bytes);
    CHECK_FALSE(fs::exists(out + ".tmp"));
    CHECK(contains(e.bytes, sha256_hex(model_bytes)));
  }
  SECTION("--out naming the model file itself, by any path, is refused and the model survives") {
    fs::remove(dir / "link.hrm");
    fs::create_hard_link(model, dir / "link.hrm");
    for (const std::string& out : {model, (dir / "." / "m.hrm").string(), (dir / "link.hrm").string()}) {
      INFO(out);
      CHECK_THROWS_WITH(export_onnx_file(model, out), Catch::Contains("is the model file"));
    }
    CHECK(read_file(model) == model_bytes);
  }
  SECTION("a truncated or corrupt model gives the loader's error and writes nothing") {
    const std::string out = (dir / "bad.onnx").string();
    fs::remove(out);
    for (std::size_t keep : {std::size_t{0}, std::size_t{10}, std::size_t{30}, model_bytes.size() / 2, model_bytes.size() - 1}) {
      const std::string bad = (dir / "truncated.hrm").string();
      write_file_atomically(bad, model_bytes.substr(0, keep));
      INFO("kept " << keep << " bytes");
      CHECK_THROWS_WITH(export_onnx_file(bad, out), Catch::Contains("truncated.hrm"));
      CHECK_FALSE(fs::exists(out));
      CHECK_FALSE(fs::exists(out + ".tmp"));
    }
    std::string flipped = model_bytes;
    flipped[flipped.size() - 3] = static_cast<char>(flipped[flipped.size() - 3] ^ 0x40);
    write_file_atomically((dir / "corrupt.hrm").string(), flipped);
    CHECK_THROWS_AS(export_onnx_file((dir / "corrupt.hrm").string(), out), ParseError);
    CHECK_FALSE(fs::exists(out));
  }
  SECTION("an unfinished checkpoint is refused unless allow_incomplete, as csv and serve refuse it") {
    TrainedModel m = load_trained_model(model);
    m.training["complete"] = false;
    const std::string partial = (dir / "m.hrm.partial").string(), out = (dir / "partial.onnx").string();
    save_trained_model(partial, m);
    fs::remove(out);
    CHECK_THROWS_WITH(export_onnx_file(partial, out),
                      Catch::Contains(partial + ": the model is an unfinished training run's checkpoint") &&
                          Catch::Contains("--allow-incomplete"));
    CHECK_FALSE(fs::exists(out));
    OnnxExportOptions o;
    o.allow_incomplete = true;
    const OnnxExport e = export_onnx_file(partial, out, o);
    CHECK(e.bytes == read_file(out));
  }
  SECTION("the graph carries the reply guard, its fallback the model's open-hand reply") {
    const TrainedModel m = load_trained_model(model);
    const OnnxExport e = export_onnx(m, {"m.hrm", "", 2});
    CHECK(contains(e.bytes, "reply_guard"));
    // parity.js (ctest onnx.parity_onnxruntime) runs it on a model whose weights overflow.
  }
  SECTION("an opset the graph cannot be written in names the operator and writes nothing") {
    const std::string out = (dir / "old.onnx").string();
    fs::remove(out);
    OnnxExportOptions o;
    o.opset = 9;
    CHECK_THROWS_WITH(export_onnx_file(model, out, o), Catch::Contains("Clip") && Catch::Contains("opset 11"));
    CHECK_FALSE(fs::exists(out));
  }
}

TEST_CASE("ONNX export --mirror ends the graph in the mirroring, within the Sentis operators", "[export][onnx]") {
  const TrainedModel m = train_small({{"type", "fcnn"}, {"hidden", {8}}, {"between", {"none"}}}, "euler-sincos", 1);
  const OnnxExport plain = export_onnx(m, {"m.hrm", "00", 2});
  OnnxExportOptions o;
  o.mirror = true;
  const OnnxExport mirrored = export_onnx(m, {"m.hrm", "00", 2}, o);
  CHECK(!contains(plain.bytes, "mirror/signs"));
  CHECK(contains(mirrored.bytes, "mirror/signs"));
  // One Mul by the sign row, then the canonical range: a Greater, a Where, an Add and a Min.
  CHECK(mirrored.nodes == plain.nodes + 5);
  for (const auto& [op, n] : mirrored.operators) {
    INFO(op);
    CHECK(kSentisOps.count(op) == 1);
  }
  CHECK(mirrored.opset == plain.opset);
}
