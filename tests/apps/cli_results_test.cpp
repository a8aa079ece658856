// The apps as programs: a figure is never reported over no rows, an option never does nothing,
// and a message never echoes a whole value. Each refusal exits 1 with one "error:" line, before
// any figure is printed or any file written.
#include <catch2/catch.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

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

std::string under(const ScratchDir& d, const std::string& name) { return (d.path() / name).string(); }

void check_refused(const AppResult& r, const std::string& what) {
  INFO("stdout: " << r.out << "\nstderr: " << r.err);
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Catch::Contains("error: ") && Catch::Contains(what));
  CHECK(r.err.find('\n') == r.err.size() - 1);  // one line
}

}  // namespace

TEST_CASE("eval refuses to report figures over no rows, naming what removed them", "[apps][rows]") {
  ScratchDir d("results-eval");
  const std::string csv = under(d, "x.csv"), metrics = under(d, "m.json");
  write_recording(csv, synthesize({.fingers = 3, .rows = 200, .seed = 5}));
  const AppResult r = run_app(train_bin(), {"eval", "--model", small_fcnn_file(1), "--data", csv, "--filter",
                                            "1e-300", "--metrics", metrics});
  check_refused(r, "the outlier filter (--filter 1e-300) dropped all 200 rows");
  CHECK_THAT(r.out, !Catch::Contains("rows evaluated"));
  CHECK_FALSE(fs::exists(metrics));
  const AppResult ok = run_app(train_bin(), {"eval", "--model", small_fcnn_file(1), "--data", csv, "--filter", "3"});
  CHECK(ok.code == 0);
}

TEST_CASE("export refuses an unfinished checkpoint unless --allow-incomplete, as csv and serve do",
          "[apps][export]") {
  ScratchDir d("results-export");
  TrainedModel m = load_trained_model(small_fcnn_file(1));
  m.training["complete"] = false;
  m.training["best_epoch"] = 3;
  const std::string partial = under(d, "m.hrm.partial"), onnx = under(d, "m.onnx");
  save_trained_model(partial, m);
  check_refused(run_app(predict_bin(), {"export", "--model", partial, "--out", onnx}),
                partial + ": the model is an unfinished training run's checkpoint");
  CHECK_FALSE(fs::exists(onnx));
  const AppResult ok = run_app(predict_bin(), {"export", "--model", partial, "--out", onnx, "--allow-incomplete"});
  INFO(ok.err);
  CHECK(ok.code == 0);
  CHECK(fs::exists(onnx));
}

TEST_CASE("csv checks TimeStamp on input: finite, never decreasing, no sub-microsecond steps", "[apps][time]") {
  ScratchDir d("results-time");
  const std::string header = "TimeStamp,ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n";
  const struct {
    const char* second;
    const char* what;
  } cases[] = {{"1e-310", "a step of 1e-310 s"}, {"nan", "expected a finite number of seconds"},
               {"-1", "time goes backwards"}};
  for (const auto& c : cases) {
    INFO(c.second);
    const std::string in = under(d, "g.csv"), out = under(d, "p.csv");
    std::ofstream(in) << header << "0,0.1,0.2,0.3,0.4\n" << c.second << ",0.5,0.5,0.5,0.5\n0.1,0,0,0,0\n";
    for (const bool smooth : {false, true}) {
      std::vector<std::string> args = {"csv", "--model", small_fcnn_file(1), "--in", in, "--out", out};
      if (smooth) args.insert(args.end(), {"--smooth", "1,0.3"});
      check_refused(run_app(predict_bin(), args), in + ":3: column 'TimeStamp': " + c.what);
      CHECK_FALSE(fs::exists(out));
    }
  }
}

TEST_CASE("config mistakes are refused by name: duplicate keys, keys that do nothing, long values cut",
          "[apps][config]") {
  ScratchDir d("results-config");
  const std::string csv = under(d, "x.csv"), cfg = under(d, "c.json");
  write_recording(csv, synthesize({.fingers = 3, .rows = 200, .seed = 5}));
  const auto train_with = [&](const std::string& config) {
    std::ofstream(cfg, std::ios::binary) << config;
    return run_app(train_bin(), {"--config", cfg, "--data", csv, "--out", under(d, "m.hrm"), "--epochs", "1"});
  };
  check_refused(train_with("{\"training\": {\"loss\": \"bogus\",\n  \"loss\": \"mse\"}}"),
                cfg + ": duplicate key 'loss' at line 2, column 3 (byte 33); the first is at line 1, column 15");
  check_refused(train_with(R"({"training": {"warmup_epochs": 5}})"),
                cfg + ".training.warmup_epochs: is set (to 5) but does nothing because training.schedule is "
                      "\"plateau\"");
  // Values of a megabyte or more are cut to a short excerpt with their size.
  const std::string mb(1 << 20, 'x');
  for (const std::string& config :
       {R"({"encoding": {"name": ")" + mb + R"("}})", R"({"description": [")" + mb + R"("]})",
        R"({"model": {"type": ")" + mb + R"("}})", R"({"training": {"loss": ")" + mb + R"("}})",
        R"({"model": {"type": "fcnn", "hidden": [8], "between": [")" + mb + R"("]}})", R"({")" + mb + R"(": 1})"}) {
    const AppResult r = train_with(config);
    INFO(r.err.substr(0, 300));
    CHECK(r.code == 1);
    CHECK(r.err.size() < 400);
    CHECK(r.out.size() < 1000);  // the progress line cuts model.type too
    CHECK_THAT(r.err, Catch::Contains("bytes)"));
  }
  CHECK_FALSE(fs::exists(under(d, "m.hrm")));
}

TEST_CASE("train with --test-data says that the config's own test split is not used", "[apps][config]") {
  ScratchDir d("results-test-data");
  const std::string a = under(d, "a.csv"), b = under(d, "b.csv"), out = under(d, "m.hrm");
  write_recording(a, synthesize({.fingers = 3, .rows = 300, .seed = 1}));
  write_recording(b, synthesize({.fingers = 3, .rows = 100, .seed = 2}));
  const std::string cfg = std::string(HANDRETARGET_SOURCE_DIR) + "/configs/fcnn.json";  // sets both keys
  const AppResult r =
      run_app(train_bin(), {"--config", cfg, "--data", a, "--test-data", b, "--epochs", "1", "--out", out});
  INFO("stdout: " << r.out << "\nstderr: " << r.err);
  CHECK(r.code == 0);
  CHECK_THAT(r.err, Catch::Contains("note: " + cfg + ": split.mode and split.test_fraction not used: the "
                                    "--test-data files are the test rows"));
  // Without --test-data the split applies, and nothing is said.
  const AppResult split = run_app(train_bin(), {"--config", cfg, "--data", a, "--epochs", "1", "--out", out + "2"});
  CHECK(split.code == 0);
  CHECK_THAT(split.err, !Catch::Contains("not used"));
}

TEST_CASE("eval prints and plots the figures its metrics file holds", "[apps][cli]") {
  ScratchDir d("results-print");
  const std::string csv = under(d, "x.csv"), metrics = under(d, "m.json"), plots = under(d, "plots");
  write_recording(csv, synthesize({.fingers = 3, .rows = 120, .seed = 8}));
  const AppResult r =
      run_app(train_bin(), {"eval", "--model", small_fcnn_file(1), "--data", csv, "--metrics", metrics, "--plots", plots});
  INFO("stdout: " << r.out << "\nstderr: " << r.err);
  REQUIRE(r.code == 0);
  std::ifstream in(metrics);
  const nlohmann::json m = nlohmann::json::parse(in);
  char line[200];
  std::snprintf(line, sizeof line, "  rows evaluated     %ld\n", m["rows"].get<long>());
  CHECK_THAT(r.out, Catch::Contains(line));
  std::snprintf(line, sizeof line, "  MAE mean / worst   %.3f / %.3f deg\n", m["mae_deg"].get<double>(),
                m["mae_deg_worst"].get<double>());
  CHECK_THAT(r.out, Catch::Contains(line));
  std::snprintf(line, sizeof line, "  geodesic mean / p95 / worst joint  %.3f / %.3f / %.3f deg (%s)\n",
                m["geod_deg"].get<double>(), m["geod_deg_p95"].get<double>(), m["geod_deg_worst"].get<double>(),
                m["geod_deg_worst_joint"].get<std::string>().c_str());
  CHECK_THAT(r.out, Catch::Contains(line));
  std::snprintf(line, sizeof line, "    %-10s %7.3f", m["mae_deg_per_angle"][0]["angle"].get<std::string>().c_str(),
                m["mae_deg_per_angle"][0]["mae_deg"].get<double>());
  CHECK_THAT(r.out, Catch::Contains(line));
  CHECK(m["dropped_outliers"] == 0);
  CHECK_FALSE(m.contains("ensemble_members"));
  // No baseline and no loss curve in an evaluation; the per-angle and per-joint charts are there.
  CHECK_THAT(r.out, !Catch::Contains("baseline"));
  CHECK(fs::exists(fs::path(plots) / "mae_per_joint.svg"));
  CHECK(fs::exists(fs::path(plots) / "geodesic_per_joint.svg"));
  CHECK_FALSE(fs::exists(fs::path(plots) / "loss_curve.svg"));
}
