// `handretarget-train eval --model A B ...`: several models are evaluated as their chordal-mean
// ensemble (train/ensemble.h); one model as before; a missing member is refused by name.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "apps/run_app.h"
#include "handretarget/data/csv.h"
#include "handretarget/data/synthetic.h"
#include "handretarget/io/trained_model.h"
#include "serve/serve_test_util.h"
#include "support/scratch_dir.h"

using namespace handretarget;
using namespace handretarget::test;
namespace fs = std::filesystem;

namespace {
nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}
}  // namespace

TEST_CASE("eval: several models are one chordal-mean ensemble", "[train][ensemble][cli]") {
  ScratchDir d("ensemble-cli");
  const std::string csv = (d.path() / "x.csv").string();
  write_recording(csv, synthesize({.fingers = 3, .rows = 200, .seed = 5}));
  const std::string model = small_fcnn_file(1);
  const std::string one = (d.path() / "one.json").string(), two = (d.path() / "two.json").string();

  const AppResult single = run_app(train_bin(), {"eval", "--model", model, "--data", csv, "--metrics", one});
  INFO(single.err);
  REQUIRE(single.code == 0);
  CHECK_FALSE(read_json(one).contains("ensemble_members"));

  // A second model: the same architecture trained at another context would not pair, so the
  // same file with its first weight nudged (a distinct model the ensemble must accept).
  TrainedModel other = load_trained_model(model);
  other.model->parameters().front().mutable_value()(0, 0) += 0.25f;
  const std::string model2 = (d.path() / "other.hrm").string();
  save_trained_model(model2, other);
  const AppResult pair = run_app(train_bin(), {"eval", "--model", model, model2, "--data", csv, "--metrics", two});
  INFO(pair.err);
  REQUIRE(pair.code == 0);
  CHECK_THAT(pair.out, Catch::Contains("chordal-mean ensemble of 2 models"));
  const nlohmann::json a = read_json(one), b = read_json(two);
  CHECK(b["ensemble_members"] == 2);
  CHECK(b["rows"] == a["rows"]);

  // The same model twice is refused naming both arguments: the same path, another spelling of
  // it, a hard link and a byte-for-byte copy.
  const std::string base = (d.path() / "a.hrm").string(), dotted = (d.path() / "." / "a.hrm").string();
  const std::string link = (d.path() / "link.hrm").string(), copy = (d.path() / "copy.hrm").string();
  fs::copy_file(model, base);
  fs::create_hard_link(base, link);
  fs::copy_file(base, copy);
  for (const std::string& again : {base, dotted, link, copy}) {
    const AppResult twice = run_app(train_bin(), {"eval", "--model", base, again, "--data", csv});
    INFO(again << ": " << twice.err);
    CHECK(twice.code == 1);
    CHECK_THAT(twice.err, Catch::Contains(again + " is the same model as " + base));
    CHECK_THAT(twice.out, !Catch::Contains("rows evaluated"));
  }

  const std::string missing = (d.path() / "nope.hrm").string();
  const AppResult bad = run_app(train_bin(), {"eval", "--model", model, missing, "--data", csv});
  CHECK(bad.code == 1);
  CHECK_THAT(bad.err, Catch::Contains("error: "));
  CHECK_THAT(bad.err, Catch::Contains("nope.hrm"));
}
