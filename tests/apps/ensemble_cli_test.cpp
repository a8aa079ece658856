// `handretarget-train eval --model A B ...`: several models are evaluated as their chordal-mean
// ensemble (train/ensemble.h); one model as before; a missing member is refused by name.
#include <catch2/catch.hpp>

#include <fstream>

#include <nlohmann/json.hpp>

#include "apps/run_app.h"
#include "handretarget/data/csv.h"
#include "handretarget/data/synthetic.h"
#include "serve/serve_test_util.h"
#include "support/scratch_dir.h"

using namespace handretarget;
using namespace handretarget::test;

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

  const AppResult pair = run_app(train_bin(), {"eval", "--model", model, model, "--data", csv, "--metrics", two});
  INFO(pair.err);
  REQUIRE(pair.code == 0);
  CHECK_THAT(pair.out, Catch::Contains("chordal-mean ensemble of 2 models"));
  const nlohmann::json a = read_json(one), b = read_json(two);
  CHECK(b["ensemble_members"] == 2);
  // Two copies of one model average to that model.
  CHECK(b["geod_deg"].get<double>() == Approx(a["geod_deg"].get<double>()).epsilon(1e-9));
  CHECK(b["rows"] == a["rows"]);

  const std::string missing = (d.path() / "nope.hrm").string();
  const AppResult bad = run_app(train_bin(), {"eval", "--model", model, missing, "--data", csv});
  CHECK(bad.code == 1);
  CHECK_THAT(bad.err, Catch::Contains("error: "));
  CHECK_THAT(bad.err, Catch::Contains("nope.hrm"));
}
