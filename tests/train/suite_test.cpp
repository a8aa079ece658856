// The experiment suite on two tiny configs: runs, writes metrics and a report, resumes.
#include <catch2/catch.hpp>

#include <filesystem>

#include "handretarget/data/csv.h"
#include "handretarget/data/synthetic.h"
#include "handretarget/io/atomic_file.h"
#include "handretarget/train/config.h"
#include "handretarget/train/suite.h"

using namespace handretarget;
namespace fs = std::filesystem;

TEST_CASE("suite name patterns", "[train][suite]") {
  CHECK(suite_name_matches("fcnn-pca-output-30", ""));
  CHECK(suite_name_matches("fcnn-pca-output-30", "pca-output"));
  CHECK(suite_name_matches("fcnn-pca-output-30", "fcnn-*-30"));
  CHECK_FALSE(suite_name_matches("transformer-pca-output-30", "fcnn-*"));
  CHECK(suite_name_matches("fcnn-sincos", "fcnn-sinco?"));
}

TEST_CASE("every generated synergy config parses", "[train][suite][config]") {
  const fs::path dir = fs::path(HANDRETARGET_SOURCE_DIR) / "configs" / "synergies";
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".json") continue;
    INFO(e.path().string());
    CHECK_NOTHROW(TrainConfig::from_file(e.path().string()));
    ++n;
  }
  CHECK(n == 52);  // the paper's 18 experiments x 2 models, plus 8 x 2 with the plain MSE term
}

TEST_CASE("suite trains each config once, resumes, and writes a report", "[train][suite][e2e]") {
  const fs::path root = fs::temp_directory_path() / "hr_suite_test";
  fs::remove_all(root);
  fs::create_directories(root / "configs");
  const std::string csv = (root / "synth.csv").string();
  write_recording(csv, synthesize({.fingers = 3, .rows = 500, .seed = 8}));
  const nlohmann::json model = {{"type", "fcnn"}, {"hidden", {32, 16}}, {"between", {"batchnorm", "none"}}};
  write_file_atomically((root / "configs" / "fcnn-sincos.json").string(),
                        nlohmann::json({{"model", model}}).dump());
  write_file_atomically(
      (root / "configs" / "fcnn-pca-output-30.json").string(),
      nlohmann::json({{"model", model}, {"synergy", {{"mode", "pca-output"}, {"components", 30}, {"components_of", 62}}}})
          .dump());
  SuiteOptions o;
  o.configs = {(root / "configs").string()};
  o.data = {csv};
  o.out_dir = (root / "out").string();
  o.epochs = 2;
  auto runs = run_suite(o);
  REQUIRE(runs.size() == 2);
  CHECK(runs[0].name == "fcnn-pca-output-30");
  CHECK(runs[0].variant == "pca-output-30");
  CHECK_FALSE(runs[0].skipped);
  CHECK(runs[0].metrics["synergy"]["components"] == 20);  // round(30 * 42 / 62)
  CHECK(fs::exists(root / "out" / "fcnn-sincos" / "model.hrm"));
  CHECK(fs::exists(root / "out" / "fcnn-sincos" / "loss_curve.svg"));
  const std::string report = write_suite_report(runs, o);
  const std::string text = read_file(report);
  CHECK(text.find("| sincos |") != std::string::npos);
  CHECK(text.find("pca-cumulative-variance.svg") != std::string::npos);
  CHECK(fs::exists(root / "out" / "svg" / "mae-per-angle-fcnn.svg"));
  // Every part of the report, once each, in order; and the files its links name.
  CHECK(text.rfind("# ", 0) == 0);  // the title first
  std::size_t at = 0;
  for (const char* part : {"## Best test figures per variant", "| Weart SDK blend (baseline) |", "## Runs",
                           "## Selection-loss curves", "## PCA: cumulative explained variance",
                           "## Per-angle MAE (degrees)", "### fcnn"}) {
    INFO(part);
    const std::size_t found = text.find(part, at);
    REQUIRE(found != std::string::npos);
    CHECK(text.find(part, found + 1) == std::string::npos);
    at = found;
  }
  for (const char* svg : {"loss-fcnn-sincos.svg", "loss-fcnn-pca-output-30.svg", "val-loss-fcnn.svg",
                          "pca-cumulative-variance.svg"}) {
    INFO(svg);
    CHECK(text.find(std::string("svg/") + svg) != std::string::npos);
    CHECK(fs::exists(root / "out" / "svg" / svg));
  }
  // Second call: everything is skipped; --only narrows the selection.
  o.only = "sincos";
  runs = run_suite(o);
  REQUIRE(runs.size() == 1);
  CHECK(runs[0].skipped);
  // --no-train reports only what exists: a new config without metrics is left out.
  write_file_atomically((root / "configs" / "fcnn-euler-raw.json").string(),
                        nlohmann::json({{"model", model}, {"encoding", {{"name", "euler-raw"}}}}).dump());
  o.only = "";
  o.no_train = true;
  runs = run_suite(o);
  CHECK(runs.size() == 2);
  CHECK_FALSE(fs::exists(root / "out" / "fcnn-euler-raw"));
  fs::remove_all(root);
}
