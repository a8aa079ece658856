// The model file's plan section (io/model_plan.h): the serialised step list read back from a
// file answers bit for bit as the Predictor on every model kind and encoding, on synthetic rows
// and on every row of a real recording; older files still load and `upgrade` converts them; the
// reader refuses every malformed plan naming the step and field.
#include <catch2/catch.hpp>

#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "handretarget/core/errors.h"
#include "handretarget/core/plan_program.h"
#include "handretarget/core/random.h"
#include "handretarget/data/synthetic.h"
#include "handretarget/io/atomic_file.h"
#include "handretarget/io/model_file.h"
#include "handretarget/io/model_plan.h"
#include "handretarget/io/trained_model.h"
#include "handretarget/serve/glove_inputs.h"
#include "handretarget/serve/predictor.h"
#include "handretarget/train/config.h"
#include "handretarget/train/trainer.h"
#include "support/scratch_dir.h"

using namespace handretarget;
namespace fs = std::filesystem;

namespace {

TrainedModel train_small(const nlohmann::json& model, const std::string& encoding, int context, int fingers,
                         const nlohmann::json& synergy = nullptr) {
  SynthOptions so;
  so.fingers = fingers;
  so.rows = 300;
  so.seed = 11;
  nlohmann::json cfg = {{"model", model},
                        {"encoding", {{"name", encoding}}},
                        {"data", {{"context", context}}},
                        {"training", {{"epochs", 1}, {"batch_size", 64}, {"seed", 3}}}};
  if (!synergy.is_null()) cfg["synergy"] = synergy;
  TrainResult r = train_model(TrainConfig::from_json(cfg, "model-plan-test"), {synthesize(so)}, {}, TrainOptions{});
  return std::move(r.model);
}

struct Case {
  const char* name;
  nlohmann::json model;
  const char* encoding;
  int context;
  int fingers;
  nlohmann::json synergy;
};

// The model kinds of the Unity parity matrix (tests/unity/runtime_test.sh), at small sizes:
// both architectures, contexts 1 and > 1, every encoding, the synergy modes, odd widths, a
// transformer without encoder layers.
std::vector<Case> model_matrix() {
  const nlohmann::json fcnn = {{"type", "fcnn"}, {"hidden", {24, 17}}, {"between", {"batchnorm", "dropout"}}};
  const nlohmann::json fcnn_odd = {{"type", "fcnn"},
                                   {"hidden", {40, 24, 17}},
                                   {"between", {"none", "batchnorm", "dropout"}},
                                   {"leaky_slope", 0.2}};
  const nlohmann::json tr = {{"type", "transformer"}, {"d_model", 16}, {"heads", 2}, {"layers", 1},
                             {"ff", 24},            {"embed_hidden", 12}, {"head_hidden", 10}};
  const nlohmann::json tr2 = {{"type", "transformer"}, {"d_model", 24}, {"heads", 3}, {"layers", 2},
                              {"ff", 40},            {"embed_hidden", 12}, {"head_hidden", 12}};
  const nlohmann::json tr0 = {{"type", "transformer"}, {"d_model", 16}, {"layers", 0},
                              {"embed_hidden", 8},    {"head_hidden", 8}, {"heads", 2}};
  const nlohmann::json pca_out = {{"mode", "pca-output"}, {"components", 7}};
  return {
      {"fcnn sincos c1", fcnn, "euler-sincos", 1, 5, nullptr},
      {"fcnn sincos c4", fcnn, "euler-sincos", 4, 3, nullptr},
      {"fcnn rot6d c1", fcnn, "rot6d", 1, 5, nullptr},
      {"fcnn quat c4", fcnn, "quat", 4, 5, nullptr},
      {"fcnn raw c1", fcnn, "euler-raw", 1, 5, nullptr},
      {"fcnn pca-output c1", fcnn, "euler-sincos", 1, 5, pca_out},
      {"fcnn pca-output rot6d c4", fcnn, "rot6d", 4, 3, pca_out},
      {"fcnn pca-loss quat c1", fcnn, "quat", 1, 5, {{"mode", "pca-loss"}, {"components", 6}}},
      {"fcnn odd c2", fcnn_odd, "euler-sincos", 2, 5, nullptr},
      {"transformer sincos c1", tr, "euler-sincos", 1, 5, nullptr},
      {"transformer sincos c4", tr2, "euler-sincos", 4, 5, nullptr},
      {"transformer rot6d c1", tr2, "rot6d", 1, 3, nullptr},
      {"transformer quat c4", tr, "quat", 4, 3, nullptr},
      {"transformer pca-output quat c4", tr, "quat", 4, 3, pca_out},
      {"transformer raw c4", tr, "euler-raw", 4, 3, nullptr},
      {"transformer zero layers c3", tr0, "euler-sincos", 3, 5, nullptr},
  };
}

// Windows of 4 * context inputs: random ones in [0, 1] and a few at the edges.
std::vector<std::vector<float>> windows(int context, int n, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<std::vector<float>> out;
  for (int i = 0; i < n; ++i) {
    std::vector<float> w(static_cast<std::size_t>(4 * context));
    for (float& v : w) v = static_cast<float>(rng.uniform());
    if (i == 0) std::fill(w.begin(), w.end(), 0.0f);
    if (i == 1) std::fill(w.begin(), w.end(), 1.0f);
    out.push_back(std::move(w));
  }
  return out;
}

// The stored plan's answer and the Predictor's for one window, bit for bit.
void check_bitwise(const InferencePlan& plan, Workspace& ws, Predictor::Stream& stream, const std::vector<float>& w,
                   int n_angles, std::size_t& compared) {
  std::vector<float> a(static_cast<std::size_t>(n_angles)), b(a.size());
  plan.run(w.data(), a.data(), ws);
  stream.predict_window(w.data(), b.data());
  REQUIRE(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
  ++compared;
}

// A file edited as parsed JSON and tensors, written back with valid checksums.
std::string edited(const std::string& bytes, const std::function<void(nlohmann::json&, std::vector<NamedMatrix>&)>& edit) {
  ParsedModelFile f = parse_model_file(bytes, "edit.hrm");
  f.header.erase("tensors");
  f.header.erase("data_bytes");
  f.header.erase("data_crc32");
  edit(f.header, f.tensors);
  return serialize_model_file(f.header, f.tensors);
}

const std::string& fcnn_file() {
  static const std::string bytes = serialize_trained_model(
      train_small({{"type", "fcnn"}, {"hidden", {8, 8}}, {"between", {"batchnorm", "dropout"}}}, "euler-sincos", 2, 3));
  return bytes;
}
const std::string& transformer_file() {
  static const std::string bytes = serialize_trained_model(
      train_small({{"type", "transformer"}, {"d_model", 8}, {"heads", 2}, {"layers", 1}, {"ff", 16},
                   {"embed_hidden", 8}, {"head_hidden", 8}},
                  "quat", 3, 3, {{"mode", "pca-output"}, {"components", 5}}));
  return bytes;
}

std::string v2_fixture() { return read_file(std::string(HANDRETARGET_SOURCE_DIR) + "/tests/io/fixtures/fcnn_v2.hrm"); }

// The index of the step that is the (skip + 1)-th of its kind.
int step_of_kind(const nlohmann::json& plan, const std::string& kind, int skip = 0) {
  for (std::size_t i = 0; i < plan["steps"].size(); ++i) {
    if (plan["steps"][i]["kind"] == kind && skip-- == 0) return static_cast<int>(i);
  }
  FAIL("no step of kind " << kind);
  return -1;
}

}  // namespace

TEST_CASE("the stored plan answers bit for bit as the Predictor on every model kind and encoding",
          "[io][model-plan]") {
  std::size_t compared = 0;
  for (const Case& c : model_matrix()) {
    INFO(c.name);
    const std::string bytes = serialize_trained_model(train_small(c.model, c.encoding, c.context, c.fingers, c.synergy));
    TrainedModel m = parse_trained_model(bytes, "m.hrm");
    REQUIRE(m.format_version == kModelFormatVersion);
    REQUIRE(m.stored_plan != nullptr);
    const std::shared_ptr<const InferencePlan> plan = m.stored_plan;
    const int n_angles = m.layout.n_angles();
    CHECK(plan->input_size() == 4 * c.context);
    CHECK(plan->output_size() == n_angles);
    const Predictor p(std::move(m));
    Predictor::Stream s = p.make_stream();
    const auto ws = plan->make_workspace();
    for (const std::vector<float>& w : windows(c.context, 64, 5)) check_bitwise(*plan, *ws, s, w, n_angles, compared);
  }
  CHECK(compared == model_matrix().size() * 64);
}

TEST_CASE("the stored plan answers bit for bit as the Predictor on every row of a real recording",
          "[io][model-plan][real-data]") {
  const fs::path file = fs::path(HANDRETARGET_SHARED_DATA_DIR) / "hand_dataset_3_fingers.csv";
  if (!fs::exists(file)) {
    WARN("SKIPPED: " << file.string() << " not found (the real recordings are not in the repository)");
    return;
  }
  const GloveInputs g = read_glove_inputs(file.string());
  REQUIRE(g.rows() > 1000);
  const nlohmann::json tr = {{"type", "transformer"}, {"d_model", 16}, {"heads", 2}, {"layers", 1},
                             {"ff", 24},            {"embed_hidden", 12}, {"head_hidden", 10}};
  const nlohmann::json fcnn = {{"type", "fcnn"}, {"hidden", {24, 17}}, {"between", {"batchnorm", "dropout"}}};
  struct Real {
    nlohmann::json model;
    const char* encoding;
    int context;
  };
  for (const Real& r : {Real{fcnn, "euler-sincos", 1}, Real{fcnn, "quat", 4}, Real{tr, "rot6d", 4}}) {
    INFO(r.model.dump() << " " << r.encoding << " context " << r.context);
    TrainedModel m = parse_trained_model(serialize_trained_model(train_small(r.model, r.encoding, r.context, 3)), "m.hrm");
    const std::shared_ptr<const InferencePlan> plan = m.stored_plan;
    REQUIRE(plan != nullptr);
    const int n_angles = m.layout.n_angles();
    const Predictor p(std::move(m));
    Predictor::Stream s = p.make_stream();
    const auto ws = plan->make_workspace();
    // The windows a stream builds (the first frame fills the older slots), from the file's rows.
    std::vector<float> w(static_cast<std::size_t>(4 * r.context));
    std::size_t compared = 0;
    for (long i = 0; i < g.rows(); ++i) {
      for (int t = 0; t < r.context; ++t) {
        const long row = std::max(0L, i - (r.context - 1 - t));
        for (int c = 0; c < 4; ++c) w[static_cast<std::size_t>(4 * t + c)] = static_cast<float>(g.inputs(row, c));
      }
      check_bitwise(*plan, *ws, s, w, n_angles, compared);
    }
    CHECK(compared == static_cast<std::size_t>(g.rows()));
  }
}

TEST_CASE("serialize_plan and read_plan round-trip a program exactly", "[io][model-plan]") {
  const TrainedModel m = parse_trained_model(transformer_file(), "t.hrm");
  const PlanProgram program = prediction_program(m);
  const SerializedPlan s = serialize_plan(program, "plan.");
  std::map<std::string, const Matrix*> blobs;
  for (const NamedPlanBlob& b : s.blobs) blobs[b.name] = &b.value;
  const PlanProgram back = read_plan(
      s.json, [&](const std::string& n) { return blobs.count(n) ? blobs.at(n) : nullptr; }, "plan.", read_plan_kernel);
  const SerializedPlan again = serialize_plan(back, "plan.");
  CHECK(again.json == s.json);
  REQUIRE(again.blobs.size() == s.blobs.size());
  for (std::size_t i = 0; i < s.blobs.size(); ++i) {
    CHECK(again.blobs[i].name == s.blobs[i].name);
    CHECK(again.blobs[i].value == s.blobs[i].value);
  }
  // Every step kind of a pca-output quat transformer: the network's, then the tail's.
  std::set<std::string> kinds;
  for (const nlohmann::json& step : s.json["steps"]) kinds.insert(step["kind"].get<std::string>());
  for (const char* k : {"dense", "layer_norm", "add_rows", "attention", "combine_rows", "scale_shift_f64", "quat_to_euler"}) {
    CHECK(kinds.count(k) == 1);
  }
}

TEST_CASE("a version-2 file loads without a plan, and upgrade writes it as version 3 with the same answers",
          "[io][model-plan][upgrade]") {
  const std::string v2 = v2_fixture();
  const TrainedModel old = parse_trained_model(v2, "fcnn_v2.hrm");
  CHECK(old.format_version == 2u);
  CHECK(old.header_protected);
  CHECK(old.stored_plan == nullptr);

  test::ScratchDir dir("model-plan-upgrade");
  const std::string in = (dir.path() / "old.hrm").string(), out = (dir.path() / "new.hrm").string();
  write_file_atomically(in, v2);
  const TrainedModel up = upgrade_model_file(in, out);
  CHECK(up.format_version == 2u);  // what was read
  const TrainedModel now = load_trained_model(out);
  CHECK(now.format_version == 3u);
  REQUIRE(now.stored_plan != nullptr);
  const Predictor p(parse_trained_model(v2, "fcnn_v2.hrm"));
  Predictor::Stream s = p.make_stream();
  const auto ws = now.stored_plan->make_workspace();
  std::size_t compared = 0;
  for (const std::vector<float>& w : windows(2, 50, 9)) check_bitwise(*now.stored_plan, *ws, s, w, p.n_angles(), compared);
  // The model itself is unchanged: its tensors and header parts are those of the old file.
  CHECK(now.model->named_state().size() == old.model->named_state().size());
  for (std::size_t i = 0; i < now.model->named_state().size(); ++i) {
    CHECK(*now.model->named_state()[i].second == *old.model->named_state()[i].second);
  }

  // Refusals, each before anything is written.
  const std::string before = read_file(out);
  CHECK_THROWS_WITH(upgrade_model_file(in, out), Catch::Contains("--out") && Catch::Contains("exists") &&
                                                     Catch::Contains("refusing to overwrite"));
  CHECK(read_file(out) == before);
  CHECK_THROWS_WITH(upgrade_model_file(in, in), Catch::Contains("same file"));
  const std::string out2 = (dir.path() / "new2.hrm").string();
  CHECK_THROWS_WITH(upgrade_model_file(out, out2),
                    Catch::Contains("already model format version 3") && Catch::Contains("nothing to upgrade"));
  CHECK_FALSE(fs::exists(out2));
  CHECK_THROWS_WITH(upgrade_model_file((dir.path() / "missing.hrm").string(), out2), Catch::Contains("missing.hrm"));
  CHECK_THROWS_AS(upgrade_model_file(in, (dir.path() / "no-dir" / "x.hrm").string()), IoError);

  // The version-1 fixture upgrades too.
  const std::string v1in = (dir.path() / "v1.hrm").string(), v1out = (dir.path() / "v1-up.hrm").string();
  write_file_atomically(v1in, read_file(std::string(HANDRETARGET_SOURCE_DIR) + "/tests/io/fixtures/fcnn_v1.hrm"));
  CHECK(upgrade_model_file(v1in, v1out).format_version == 1u);
  CHECK(load_trained_model(v1out).stored_plan != nullptr);
}

TEST_CASE("a version-3 file without its plan, or with plan tensors it does not read, is refused", "[io][model-plan]") {
  const std::string& good = fcnn_file();
  CHECK_THROWS_WITH(parse_trained_model(edited(good, [](nlohmann::json& h, auto&) { h.erase("plan"); }), "m.hrm"),
                    Catch::StartsWith("m.hrm: header.plan: missing"));
  CHECK_THROWS_WITH(parse_trained_model(edited(good,
                                               [](nlohmann::json&, std::vector<NamedMatrix>& t) {
                                                 t.push_back({"plan.999.weight", Matrix::Zero(1, 1)});
                                               }),
                                        "m.hrm"),
                    Catch::Contains("m.hrm: tensor 'plan.999.weight' is not read by any plan step"));
  CHECK_THROWS_WITH(parse_trained_model(edited(good,
                                               [](nlohmann::json&, std::vector<NamedMatrix>& t) {
                                                 for (const NamedMatrix& m : std::vector<NamedMatrix>(t)) {
                                                   if (m.name == "plan.0.weight") t.push_back(m);
                                                 }
                                               }),
                                        "m.hrm"),
                    Catch::Contains("tensor 'plan.0.weight' appears twice"));
}

TEST_CASE("the plan reader refuses every malformed step naming the step and field", "[io][model-plan]") {
  const std::string& fcnn = fcnn_file();
  const std::string& tr = transformer_file();
  const nlohmann::json plan_f = parse_model_file(fcnn, "f").header["plan"];
  const nlohmann::json plan_t = parse_model_file(tr, "t").header["plan"];
  const int dense = step_of_kind(plan_f, "dense"), dense2 = step_of_kind(plan_f, "dense", 1), sincos = step_of_kind(plan_f, "degrees_from_sincos");
  const int attn = step_of_kind(plan_t, "attention"), ln = step_of_kind(plan_t, "layer_norm");
  const int scaler = step_of_kind(plan_f, "scale_shift_f64"), combine = step_of_kind(plan_t, "combine_rows");
  const std::string d = std::string("header.plan.steps[").append(std::to_string(dense)).append("]");
  const std::string bias_name = std::string("plan.").append(std::to_string(dense)).append(".bias");
  struct Bad {
    const std::string* file;
    std::function<void(nlohmann::json& plan, std::vector<NamedMatrix>& tensors)> edit;
    std::string message;
  };
  auto step = [](nlohmann::json& plan, int i) -> nlohmann::json& { return plan["steps"][static_cast<std::size_t>(i)]; };
  const std::vector<Bad> cases = {
      {&fcnn, [](auto& p, auto&) { p["version"] = 2; }, "header.plan.version: 2, this build reads plan version 1"},
      {&fcnn, [](auto& p, auto&) { p["buffers"][0] = 5; }, "header.plan.buffers[0]: 5 floats, but the input has 8"},
      {&fcnn, [](auto& p, auto&) { p["buffers"][1] = 1 << 25; }, "header.plan.buffers[1]: 33554432 floats"},
      {&fcnn, [](auto& p, auto&) { p["buffers"][1] = -1; }, "header.plan.buffers[1]: -1 floats"},
      {&fcnn, [](auto& p, auto&) { p["output_buffer"] = 0; }, "header.plan.output_buffer: 0 is outside"},
      {&fcnn, [](auto& p, auto&) { p["steps"] = nlohmann::json::array(); }, "header.plan.steps: 0 steps"},
      {&fcnn, [&](auto& p, auto&) { step(p, dense)["x"][0] = 999; }, d + ".x: buffer 999 does not exist"},
      {&fcnn, [&](auto& p, auto&) { step(p, dense)["x"][1] = 3; }, d + ".x: a [1,8] block at offset 3"},
      {&fcnn, [&](auto& p, auto&) { step(p, dense)["x"] = {0, 0}; }, d + ".x: expected [buffer, offset, stride]"},
      {&fcnn, [&](auto& p, auto&) { step(p, dense)["x"][2] = -4; }, d + ".x: offset 0 or stride -4 out of range"},
      {&fcnn, [&](auto& p, auto&) { step(p, dense)["y"][0] = 0; }, d + ".y: is buffer 0, which the step also reads"},
      {&fcnn, [&](auto& p, auto&) { step(p, dense)["rows"] = 0; }, d + ".rows: 0 is outside [1,"},
      {&fcnn, [&](auto& p, auto&) { step(p, dense)["rows"] = "1"; }, d + ".rows: expected an integer"},
      {&fcnn, [&](auto& p, auto&) { step(p, dense)["act"] = "relu"; }, d + ".act: \"relu\" is not one of"},
      {&fcnn, [&](auto& p, auto&) { step(p, dense)["slope"] = 1e39; }, d + ".slope: 1e+39 is not a finite float32"},
      {&fcnn, [&](auto& p, auto&) { step(p, dense).erase("y"); }, d + ": missing field 'y'"},
      {&fcnn, [&](auto& p, auto&) { step(p, dense)["kind"] = "conv"; }, d + ".kind: \"conv\" is not a step kind"},
      {&fcnn,
       [&](auto&, auto& t) { std::erase_if(t, [&](const NamedMatrix& m) { return m.name == bias_name; }); },
       d + ": missing tensor 'plan." + std::to_string(dense) + ".bias'"},
      {&fcnn,
       [&](auto&, auto& t) {
         for (NamedMatrix& m : t) {
           if (m.name == bias_name) m.value = Matrix::Zero(1, 3);
         }
       },
       "is [1,3], the step needs [1,"},
      {&fcnn,
       [&](auto& p, auto&) {
         // The first step reads a buffer no step has written yet.
         step(p, dense)["x"] = step(p, dense)["y"];
         step(p, dense)["y"][0] = static_cast<int>(p["buffers"].size()) - 1;
       },
       d + ".x: reads buffer"},
      {&fcnn, [&](auto& p, auto&) { step(p, scaler)["add"].erase(0); }, "'mul' has"},
      {&fcnn, [&](auto& p, auto&) { step(p, scaler)["mul"][2] = "x"; }, ".mul[2]: expected a number"},
      {&fcnn, [&](auto& p, auto&) { step(p, sincos)["sincos"][0] = 2; }, ".sincos[0]: 2 is not 0 (degrees) or 1"},
      {&fcnn, [&](auto& p, auto&) { step(p, sincos)["column"][4] = 1000; }, ".column[4]: 1000 is not a column in [0,"},
      {&fcnn, [&](auto& p, auto&) { step(p, sincos)["n_encoded"] = 3; }, std::string("header.plan.steps[").append(std::to_string(sincos)).append("]")},
      {&tr, [&](auto& p, auto&) { step(p, attn)["heads"] = 3; }, ".heads: 3 does not divide cols 8"},
      {&tr, [&](auto& p, auto&) { step(p, attn)["keys"] = 4; }, std::string("header.plan.steps[").append(std::to_string(attn)).append("].k")},
      {&tr, [&](auto& p, auto&) { step(p, attn)["scratch"] = step(p, attn)["q"]; }, ".scratch: is buffer"},
      {&tr, [&](auto& p, auto&) { step(p, ln)["eps"] = 0; }, ".eps: 0 must be > 0"},
      {&fcnn, [&](auto& p, auto&) { step(p, dense2)["y"] = {0, 0, 8}; }, ".y: writes buffer 0, the plan's input"},
      {&tr, [&](auto& p, auto&) { step(p, combine)["d"] = 4; }, "the step needs [5,4]"},
  };
  for (const Bad& b : cases) {
    INFO(b.message);
    const std::string bytes = edited(*b.file, [&](nlohmann::json& h, std::vector<NamedMatrix>& t) { b.edit(h["plan"], t); });
    CHECK_THROWS_AS(parse_trained_model(bytes, "bad.hrm"), ParseError);
    CHECK_THROWS_WITH(parse_trained_model(bytes, "bad.hrm"), Catch::StartsWith("bad.hrm: ") && Catch::Contains(b.message));
  }
}

TEST_CASE("dropping any one field of any plan step, or cutting any plan tensor, is a clean error", "[io][model-plan]") {
  // The structural counterpart of truncation: truncated files fail the file checksum before the
  // plan is read, so here each field and tensor goes missing with valid checksums.
  for (const std::string* file : {&fcnn_file(), &transformer_file()}) {
    const ParsedModelFile f = parse_model_file(*file, "f");
    const nlohmann::json& plan = f.header["plan"];
    std::size_t refused = 0, tried = 0;
    for (std::size_t i = 0; i < plan["steps"].size(); ++i) {
      const nlohmann::json& step = plan["steps"][i];
      for (auto field = step.begin(); field != step.end(); ++field) {
        const std::string key = field.key();
        if (key == "residual") continue;  // optional: a dense step without one is another valid step
        ++tried;
        const std::string bytes = edited(*file, [&](nlohmann::json& h, auto&) { h["plan"]["steps"][i].erase(key); });
        try {
          parse_trained_model(bytes, "cut.hrm");
        } catch (const ParseError& e) {
          ++refused;
          INFO(e.what());
          CHECK_THAT(std::string(e.what()), Catch::StartsWith(std::string("cut.hrm: header.plan.steps[").append(std::to_string(i)).append("]")));
        }
      }
    }
    CHECK(refused == tried);
    for (const NamedMatrix& t : f.tensors) {
      if (t.name.rfind("plan.", 0) != 0 || t.value.rows() < 2) continue;
      const std::string bytes = edited(*file, [&](nlohmann::json&, std::vector<NamedMatrix>& ts) {
        for (NamedMatrix& m : ts) {
          if (m.name == t.name) m.value = Matrix(m.value.topRows(m.value.rows() - 1));
        }
      });
      INFO(t.name);
      CHECK_THROWS_WITH(parse_trained_model(bytes, "cut.hrm"),
                        Catch::StartsWith("cut.hrm: header.plan.steps[") && Catch::Contains("tensor 'plan."));
    }
  }
}
