// The apps as programs: no command line can destroy an input, whatever the spelling of the
// paths; the refusal comes before any work and names both options.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "apps/run_app.h"
#include "handretarget/data/csv.h"
#include "handretarget/io/sha256.h"
#include "handretarget/io/trained_model.h"
#include "handretarget/data/synthetic.h"
#include "serve/serve_test_util.h"
#include "support/scratch_dir.h"

using namespace handretarget;
using namespace handretarget::test;
namespace fs = std::filesystem;

namespace {

struct AppDir : ScratchDir {
  fs::path dir;
  explicit AppDir(const std::string& name) : ScratchDir("apps-" + name), dir(path()) {}
};

std::string bytes_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string write_csv(const std::string& path, int fingers = 3) {
  write_recording(path, synthesize({.fingers = fingers, .rows = 300, .seed = 5}));
  return path;
}

// A fresh directory holding a recording x.csv and a copy of the small test model m.hrm, with
// their bytes as written.
struct CsvAndModel : AppDir {
  std::string csv, before, model, model_before;
  explicit CsvAndModel(const std::string& name)
      : AppDir(name), csv(write_csv(*this / "x.csv")), model(*this / "m.hrm") {
    before = bytes_of(csv);
    fs::copy_file(small_fcnn_file(1), model);
    model_before = bytes_of(model);
  }
};

// An app run must fail with exit 1, name both options on one "error:" line, do no work
// (nothing printed on stdout) and leave the file as it was.
void check_refused(const AppResult& r, const std::string& file, const std::string& before, const std::string& what) {
  INFO("stdout: " << r.out << "\nstderr: " << r.err);
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Catch::Contains(what));
  CHECK_THAT(r.err, Catch::Contains("error: "));
  CHECK(r.out.empty());
  CHECK(bytes_of(file) == before);
}

}  // namespace

TEST_CASE("train refuses an --out, --metrics or --plots file that is an input", "[apps][files]") {
  AppDir d("train-alias");
  const std::string csv = write_csv(d / "x.csv");
  const std::string before = bytes_of(csv);
  const std::string cfg = d / "c.json";
  std::ofstream(cfg) << R"({"training": {"epochs": 1}})";
  const std::string cfg_before = bytes_of(cfg);

  check_refused(run_app(train_bin(), {"--epochs", "1", "--data", csv, "--out", csv}), csv, before,
                "--out " + csv + " is the same file as --data " + csv + "; refusing to overwrite an input");
  // Another spelling, a symlink and a hard link are the same file.
  const std::string dotted = (d.dir / "." / "x.csv").string();
  check_refused(run_app(train_bin(), {"--epochs", "1", "--data", csv, "--out", dotted}), csv, before,
                "--out " + dotted + " is the same file as --data");
  fs::create_symlink(csv, d / "link.csv");
  check_refused(run_app(train_bin(), {"--epochs", "1", "--data", d / "link.csv", "--out", csv}), csv, before,
                "is the same file as --data " + (d / "link.csv"));
  fs::create_hard_link(csv, d / "hard.csv");
  check_refused(
      run_app(train_bin(), {"--epochs", "1", "--data", csv, "--out", d / "m.hrm", "--metrics", d / "hard.csv"}), csv,
      before, "--metrics " + (d / "hard.csv") + " is the same file as --data " + csv);
  check_refused(run_app(train_bin(), {"--epochs", "1", "--config", cfg, "--data", csv, "--out", cfg}), cfg, cfg_before,
                "--out " + cfg + " is the same file as --config " + cfg);
  check_refused(run_app(train_bin(), {"--epochs", "1", "--data", d / "y.csv", "--test-data", csv, "--out", d / "m.hrm",
                                      "--metrics", csv}),
                csv, before, "--metrics " + csv + " is the same file as --test-data " + csv);
  // --plots DIR writes DIR/loss_curve.svg and others: an input of that name is refused.
  fs::create_directories(d.dir / "p");
  const std::string svg = write_csv(d / "p/loss_curve.svg");
  const std::string svg_before = bytes_of(svg);
  check_refused(run_app(train_bin(), {"--epochs", "1", "--data", svg, "--out", d / "m.hrm", "--plots", d / "p"}), svg,
                svg_before, "--plots " + svg + " is the same file as --data " + svg);
  // Two outputs on one file.
  const AppResult r =
      run_app(train_bin(), {"--epochs", "1", "--data", csv, "--out", d / "m.hrm", "--metrics", d / "m.hrm"});
  CHECK(r.code == 1);
  CHECK_THAT(r.err,
             Catch::Contains("--out " + (d / "m.hrm") + " and --metrics " + (d / "m.hrm") + " are the same file"));
  CHECK_FALSE(fs::exists(d / "m.hrm"));
}

TEST_CASE("eval refuses a --metrics or --plots file that is an input", "[apps][files]") {
  const CsvAndModel d("eval-alias");
  const std::string &csv = d.csv, &before = d.before, &model = d.model, &model_before = d.model_before;
  check_refused(run_app(train_bin(), {"eval", "--model", model, "--data", csv, "--metrics", csv}), csv, before,
                "--metrics " + csv + " is the same file as --data " + csv);
  check_refused(run_app(train_bin(), {"eval", "--model", model, "--data", csv, "--metrics", model}), model,
                model_before, "--metrics " + model + " is the same file as --model " + model);
}

TEST_CASE("predict csv refuses an --out that is --in or --model", "[apps][files]") {
  const CsvAndModel d("csv-alias");
  const std::string &csv = d.csv, &before = d.before, &model = d.model, &model_before = d.model_before;
  check_refused(run_app(predict_bin(), {"csv", "--model", model, "--in", csv, "--out", csv}), csv, before,
                "--out " + csv + " is the same file as --in " + csv + "; refusing to overwrite an input");
  check_refused(run_app(predict_bin(), {"csv", "--model", model, "--in", csv, "--out", model}), model, model_before,
                "--out " + model + " is the same file as --model " + model);
  fs::create_symlink(csv, d / "link.csv");
  check_refused(run_app(predict_bin(), {"csv", "--model", model, "--in", csv, "--out", d / "link.csv"}), csv, before,
                "--out " + (d / "link.csv") + " is the same file as --in " + csv);
  // A distinct output works and leaves the input alone.
  const AppResult ok = run_app(predict_bin(), {"csv", "--model", model, "--in", csv, "--out", d / "pred.csv"});
  INFO(ok.err);
  CHECK(ok.code == 0);
  CHECK(bytes_of(csv) == before);
  CHECK(fs::file_size(d / "pred.csv") > 0);
}

TEST_CASE("finetune refuses an --out or --metrics that is an input, csv --smooth names its clock", "[apps][files]") {
  const CsvAndModel d("finetune-alias");
  const std::string &csv = d.csv, &before = d.before, &model = d.model, &model_before = d.model_before;
  check_refused(run_app(train_bin(), {"finetune", "--model", model, "--data", csv, "--out", model}), model,
                model_before, "--out " + model + " is the same file as --model " + model);
  check_refused(run_app(train_bin(), {"finetune", "--model", model, "--data", csv, "--out", d / "t.hrm", "--metrics", csv}),
                csv, before, "--metrics " + csv + " is the same file as --data " + csv);
  // A distinct output works, leaves the inputs alone and records them in the lineage.
  const AppResult ok =
      run_app(train_bin(), {"finetune", "--model", model, "--data", csv, "--out", d / "t.hrm", "--epochs", "2"});
  INFO(ok.out << ok.err);
  CHECK(ok.code == 0);
  CHECK(bytes_of(csv) == before);
  CHECK(bytes_of(model) == model_before);
  CHECK(!fs::exists(d / "t.hrm.partial"));
  const AppResult info = run_app(predict_bin(), {"info", "--model", d / "t.hrm"});
  CHECK(info.code == 0);
  CHECK_THAT(info.out, Catch::Contains("fine-tuned from:"));
  CHECK_THAT(info.out, Catch::Contains(sha256_hex(model_before)));
  // A glove log without a TimeStamp column: smoothed on the 20 Hz clock, and the summary says so;
  // with the column, on it.
  std::ofstream(d / "glove.csv") << "ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n0,0,0,0\n1,1,1,1\n0.5,0.5,0.5,0.5\n";
  std::ofstream(d / "timed.csv") << "TimeStamp,ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n0,0,0,0,0\n0.1,1,1,1,1\n";
  AppResult sm = run_app(predict_bin(), {"csv", "--model", model, "--in", d / "glove.csv", "--out", d / "s.csv", "--smooth", "4,3"});
  INFO(sm.err);
  CHECK(sm.code == 0);
  CHECK_THAT(sm.out, Catch::Contains("smoothed (One Euro 4,3) on a 20 Hz clock (no TimeStamp column)"));
  sm = run_app(predict_bin(), {"csv", "--model", model, "--in", d / "timed.csv", "--out", d / "t.csv", "--smooth", "4,3"});
  CHECK(sm.code == 0);
  CHECK_THAT(sm.out, Catch::Contains("smoothed (One Euro 4,3) on the TimeStamp column"));
}

TEST_CASE("finetune's safety options: --base-data is an input, bad values are refused by name", "[apps][files]") {
  const CsvAndModel d("finetune-safety");
  const std::string &csv = d.csv, &before = d.before, &model = d.model;
  fs::copy_file(csv, d / "b.csv");
  check_refused(run_app(train_bin(), {"finetune", "--model", model, "--data", csv, "--base-data", d / "b.csv", "--out",
                                      d / "b.csv"}),
                d / "b.csv", before, "--out " + (d / "b.csv") + " is the same file as --base-data " + (d / "b.csv"));
  const AppResult blend = run_app(train_bin(), {"finetune", "--model", model, "--data", csv, "--out", d / "t.hrm",
                                                "--blend", "0"});
  CHECK(blend.code == 2);
  CHECK_THAT(blend.err, Catch::Contains("--blend"));
  const AppResult pool = run_app(train_bin(), {"finetune", "--model", model, "--data", csv, "--out", d / "t.hrm",
                                               "--distill-rows", "0"});
  CHECK(pool.code == 1);
  CHECK_THAT(pool.err, Catch::Contains("--rehearsal needs rehearsal rows"));
  CHECK(!fs::exists(d / "t.hrm"));
  // Base data in the pool: recorded with its hash in the lineage.
  const AppResult ok = run_app(train_bin(), {"finetune", "--model", model, "--data", csv, "--base-data", csv, "--out",
                                             d / "t.hrm", "--epochs", "2", "--blend", "0.5,1", "--l2sp", "0.01"});
  INFO(ok.out << ok.err);
  REQUIRE(ok.code == 0);
  const nlohmann::json lineage = load_trained_model(d / "t.hrm").training.at("finetune");
  CHECK(lineage.at("base_data_files").at(0).at("sha256") == sha256_hex(before));
  CHECK(lineage.at("blend_weights") == nlohmann::json::array({0.5, 1.0}));
  CHECK(lineage.at("l2sp") == 0.01);
}

TEST_CASE("suite refuses data or configs among the files its runs and report write", "[apps][files]") {
  AppDir d("suite-alias");
  fs::create_directories(d.dir / "configs");
  fs::create_directories(d.dir / "out/fcnn-a");
  std::ofstream(d / "configs/fcnn-a.json") << R"({"training": {"epochs": 1}})";
  const std::string csv = write_csv(d / "out/fcnn-a/metrics.json");
  const std::string before = bytes_of(csv);
  check_refused(run_app(train_bin(), {"suite", "--configs", d / "configs", "--data", csv, "--out", d / "out"}), csv,
                before,
                "--out " + (d.dir / "out" / "fcnn-a" / "metrics.json").string() + " is the same file as --data");
  const std::string report_csv = write_csv(d / "report.md");
  const std::string report_before = bytes_of(report_csv);
  const AppResult r = run_app(train_bin(), {"suite", "--configs", d / "configs", "--data", d / "x.csv", "--out",
                                            d / "out2", "--report", d.dir.string(), "--test-data", report_csv});
  INFO(r.err);
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Catch::Contains("--report " + (d.dir / "report.md").string() + " is the same file as --test-data"));
  CHECK(bytes_of(report_csv) == report_before);
}

TEST_CASE("a killed training run leaves the finished --out alone, serve and csv refuse its checkpoint",
          "[apps][files][checkpoint]") {
  AppDir d("killed-run");
  const std::string csv = write_csv(d / "x.csv");
  const std::string out = d / "hand.hrm";
  const std::string partial = out + ".partial";
  const AppResult first = run_app(train_bin(), {"--data", csv, "--out", out, "--epochs", "2"});
  INFO(first.err);
  REQUIRE(first.code == 0);
  CHECK_FALSE(fs::exists(partial));
  const std::string before = bytes_of(out);

  // Re-training onto the same --out, killed (SIGKILL) once the first epoch's checkpoint is written.
  const AppResult killed =
      run_app(train_bin(), {"--data", csv, "--out", out, "--epochs", "1000"}, 120.0, "epoch    1/");
  CHECK(killed.code == 128 + SIGKILL);
  CHECK(bytes_of(out) == before);
  REQUIRE(fs::exists(partial));

  const AppResult refused = run_app(predict_bin(), {"csv", "--model", partial, "--in", csv, "--out", d / "p.csv"});
  CHECK(refused.code == 1);
  CHECK_THAT(refused.err, Catch::Contains(partial + ": the model is an unfinished training run's checkpoint") &&
                              Catch::Contains("--allow-incomplete"));
  CHECK_FALSE(fs::exists(d / "p.csv"));
  const AppResult allowed =
      run_app(predict_bin(), {"csv", "--model", partial, "--in", csv, "--out", d / "p.csv", "--allow-incomplete"});
  CHECK(allowed.code == 0);
  CHECK_THAT(allowed.err, Catch::Contains("warning: ") && Catch::Contains("--allow-incomplete"));
  CHECK(fs::exists(d / "p.csv"));

  const AppResult serve = run_app(predict_bin(), {"serve", "--model", partial, "--port", "0"}, 10.0);
  CHECK(serve.code == 1);
  CHECK_THAT(serve.err, Catch::Contains("unfinished training run's checkpoint"));
  CHECK_THAT(serve.out, !Catch::Contains("listening"));

  const AppResult info = run_app(predict_bin(), {"info", "--model", partial});
  CHECK(info.code == 0);
  CHECK_THAT(info.out, Catch::Contains("complete     no: an unfinished training run's checkpoint"));
  const AppResult info_done = run_app(predict_bin(), {"info", "--model", out});
  CHECK_THAT(info_done.out, !Catch::Contains("complete     no"));
}

TEST_CASE("output locations are checked before training, a directory is not a model or a config", "[apps][files]") {
  const CsvAndModel d("locations");
  const std::string &csv = d.csv, &model = d.model;
  fs::create_directories(d.dir / "configs");
  std::ofstream(d / "configs/fcnn-a.json") << R"({"training": {"epochs": 1}})";
  struct Case {
    std::vector<std::string> args;
    std::string message;
  };
  const std::vector<Case> train_cases = {
      {{"--data", csv, "--out", d / "m2.hrm", "--metrics", d / "nodir/m.json"},
       "error: --metrics " + (d / "nodir/m.json") + ": directory " + (d / "nodir") + " does not exist"},
      {{"--data", csv, "--out", d / "nodir/m2.hrm"}, "error: --out " + (d / "nodir/m2.hrm") + ": directory"},
      {{"--data", csv, "--out", d.dir.string()}, "error: --out " + d.dir.string() + ": is a directory"},
      {{"--data", csv, "--out", d / "m2.hrm", "--plots", csv},
       "error: --plots " + csv + ": " + csv + " is not a directory"},
      {{"--config", d.dir.string(), "--data", csv, "--out", d / "m2.hrm"},
       "error: " + d.dir.string() + ": is a directory, not a file"},
      {{"eval", "--model", model, "--data", csv, "--metrics", d / "nodir/m.json"},
       "error: --metrics " + (d / "nodir/m.json")},
      {{"eval", "--model", d.dir.string(), "--data", csv}, "error: " + d.dir.string() + ": is a directory, not a file"},
      {{"synth", "--fingers", "3", "--rows", "10", "--out", d / "nodir/s.csv"}, "error: --out " + (d / "nodir/s.csv")},
      {{"suite", "--configs", d / "configs", "--data", csv, "--out", csv},
       "error: --out " + csv + ": " + csv + " is not a directory"},
  };
  for (const auto& c : train_cases) {
    const AppResult r = run_app(train_bin(), c.args);
    INFO(c.args.front() << " ...\nstdout: " << r.out << "\nstderr: " << r.err);
    CHECK(r.code == 1);
    CHECK_THAT(r.err, Catch::Contains(c.message));
    CHECK_THAT(r.out, !Catch::Contains("training") && !Catch::Contains("epoch"));
  }
  CHECK_FALSE(fs::exists(d / "m2.hrm"));
  const std::vector<Case> predict_cases = {
      {{"csv", "--model", model, "--in", csv, "--out", d / "nodir/p.csv"}, "error: --out " + (d / "nodir/p.csv")},
      {{"csv", "--model", d.dir.string(), "--in", csv, "--out", d / "p.csv"},
       "error: " + d.dir.string() + ": is a directory, not a file"},
      {{"info", "--model", d.dir.string()}, "error: " + d.dir.string() + ": is a directory, not a file"},
      {{"serve", "--model", d.dir.string(), "--port", "0"},
       "error: " + d.dir.string() + ": is a directory, not a file"},
  };
  for (const auto& c : predict_cases) {
    const AppResult r = run_app(predict_bin(), c.args, 20.0);
    INFO(c.args.front() << " ...\nstdout: " << r.out << "\nstderr: " << r.err);
    CHECK(r.code == 1);
    CHECK_THAT(r.err, Catch::Contains(c.message));
  }
}
