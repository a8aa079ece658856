// handretarget-train: train a model on Unity glove logs, evaluate one, or write synthetic logs.
// Thin: parses flags, calls the library, prints progress and figures. Errors end in one line
// on stderr and a non-zero exit.
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "common/cli.h"
#include "common/utf8_args.h"
#include "handretarget/core/errors.h"
#include "handretarget/data/csv.h"
#include "handretarget/data/synthetic.h"
#include "handretarget/core/atomic_file.h"
#include "handretarget/core/paths.h"
#include "handretarget/train/config.h"
#include "handretarget/train/suite.h"
#include "handretarget/train/svg_plot.h"
#include "handretarget/train/trainer.h"

namespace hr = handretarget;
namespace fs = std::filesystem;

namespace {

constexpr const char* kUsage = R"(handretarget-train: learn glove inputs -> hand joint angles

usage:
  handretarget-train --config FILE --data A.csv [B.csv ...] --out MODEL
                     [--test-data C.csv ...] [--epochs N] [--seed S] [--context T]
                     [--metrics OUT.json] [--plots DIR] [--quiet] [--missing-abduction V]
      Train. With --test-data those files are the test set (by-file split); otherwise the
      config's split applies. The best epoch is written to MODEL as training goes.
  handretarget-train eval --model MODEL --data C.csv [...] [--metrics OUT.json]
                     [--plots DIR] [--filter Z]
      Evaluate a saved model on every row of the files (no outlier filter unless --filter Z).
      --missing-abduction V loads old 3-input logs with ThumbAbduction fixed at V (train, eval).
  handretarget-train synth --fingers 3|5 --rows N --seed S --out FILE.csv
      Write synthetic logs in the Unity logger's format (docs/synthetic-data.md).
  handretarget-train suite --configs DIR|FILE.json [...] --data A.csv [...] --out DIR
                     [--test-data C.csv ...] [--only PATTERN] [--epochs N] [--ae-epochs N]
                     [--seed S] [--report DIR] [--title TEXT] [--no-train]
      Run the experiment suite (one run per config, skipping runs whose metrics.json exists),
      then write report.md with tables and SVG charts (docs/synergies.md). --no-train only
      reports the runs that already have metrics.

Figures: test_mse is the MSE in the encoded, standardised target space (the published figure);
mae_deg is the mean over angles of the per-angle circular MAE in degrees; geod_deg is the mean
over joints of the per-joint mean geodesic angle between predicted and recorded rotations, in
degrees (docs/rotations.md). See docs/metrics.md.
)";

std::string fmt_seconds(double s) {
  char b[32];
  const long t = static_cast<long>(s + 0.5);
  std::snprintf(b, sizeof b, "%ld:%02ld", t / 60, t % 60);
  return b;
}

void print_figures(const nlohmann::json& m) {
  std::printf("  rows evaluated     %ld\n", m.value("rows", 0L));
  std::printf("  test MSE (scaled)  %.6f\n", m.value("test_mse", 0.0));
  std::printf("  MAE mean / worst   %.3f / %.3f deg\n", m.value("mae_deg", 0.0), m.value("mae_deg_worst", 0.0));
  if (m.contains("geod_deg")) {
    std::printf("  geodesic mean / p95 / worst joint  %.3f / %.3f / %.3f deg (%s)\n", m.value("geod_deg", 0.0),
                m.value("geod_deg_p95", 0.0), m.value("geod_deg_worst", 0.0),
                m.value("geod_deg_worst_joint", "").c_str());
  }
  // null when the test rows are not consecutive frames (a random split)
  if (m.contains("smoothness_true_deg") && m["smoothness_true_deg"].is_number() &&
      m.contains("geod_smoothness_true_deg") && m["geod_smoothness_true_deg"].is_number()) {
    std::printf("  frame-to-frame change, predicted / recorded: Euler %.3f / %.3f deg, geodesic %.3f / %.3f deg\n",
                m.value("smoothness_pred_deg", 0.0), m.value("smoothness_true_deg", 0.0),
                m.value("geod_smoothness_pred_deg", 0.0), m.value("geod_smoothness_true_deg", 0.0));
  }
  if (m.contains("baseline")) {
    std::printf("  baseline (Weart SDK blend) MAE mean / worst  %.3f / %.3f deg, geodesic mean %.3f deg\n",
                m["baseline"].value("mae_deg", 0.0), m["baseline"].value("mae_deg_worst", 0.0),
                m["baseline"].value("geod_deg", 0.0));
  }
  std::printf("  per-angle MAE (deg):\n");
  int k = 0;
  for (const auto& e : m["mae_deg_per_joint"]) {
    std::printf("    %-10s %7.3f%s", e["joint"].get<std::string>().c_str(), e["mae_deg"].get<double>(),
                (++k % 3 == 0) ? "\n" : "");
  }
  if (k % 3 != 0) std::printf("\n");
  if (m.contains("geod_deg_per_joint")) {
    std::printf("  per-joint geodesic error (deg):\n");
    k = 0;
    for (const auto& e : m["geod_deg_per_joint"]) {
      std::printf("    %-10s %7.3f%s", e["joint"].get<std::string>().c_str(), e["geod_deg"].get<double>(),
                  (++k % 3 == 0) ? "\n" : "");
    }
    if (k % 3 != 0) std::printf("\n");
  }
}

void write_plots(const std::string& dir, const nlohmann::json& m) {
  fs::create_directories(hr::utf8_path(dir));
  if (m.contains("history")) {
    hr::Series tr{"train loss", {}, {}}, va{m.value("selection", "validation") + " loss", {}, {}};
    for (const auto& h : m["history"]) {
      tr.x.push_back(h["epoch"]);
      tr.y.push_back(h["train_loss"]);
      va.x.push_back(h["epoch"]);
      va.y.push_back(h["val_loss"]);
    }
    hr::write_file_atomically(dir + "/loss_curve.svg",
                              hr::line_chart_svg({tr, va}, {"Loss per epoch", "epoch", "loss (scaled space)", true}));
  }
  std::vector<std::string> names;
  std::vector<double> model, base;
  for (const auto& e : m["mae_deg_per_joint"]) {
    names.push_back(e["joint"]);
    model.push_back(e["mae_deg"]);
  }
  std::vector<std::vector<double>> values{model};
  std::vector<std::string> series{"model"};
  if (m.contains("baseline")) {
    for (const auto& e : m["baseline"]["mae_deg_per_joint"]) base.push_back(e["mae_deg"]);
    values.push_back(base);
    series.push_back("Weart SDK blend");
  }
  hr::write_file_atomically(dir + "/mae_per_joint.svg",
                            hr::bar_chart_svg(names, series, values, {"Per-angle MAE on the test rows", "MAE (deg)"}));
  if (m.contains("geod_deg_per_joint")) {
    std::vector<std::string> joints;
    std::vector<std::vector<double>> geod(series.size());
    for (const auto& e : m["geod_deg_per_joint"]) {
      joints.push_back(e["joint"]);
      geod[0].push_back(e["geod_deg"]);
    }
    if (series.size() > 1) {
      for (const auto& e : m["baseline"]["geod_deg_per_joint"]) geod[1].push_back(e["geod_deg"]);
    }
    hr::write_file_atomically(dir + "/geodesic_per_joint.svg",
                              hr::bar_chart_svg(joints, series, geod,
                                                {"Per-joint geodesic error on the test rows", "geodesic error (deg)"}));
  }
}

void write_metrics(const std::string& path, const nlohmann::json& m) {
  if (!path.empty()) hr::write_file_atomically(path, m.dump(1) + "\n");
}

// --missing-abduction V: load old 3-input logs with ThumbAbduction fixed at V (a warning says so).
hr::CsvOptions csv_options(const hr::cli::Args& a) {
  hr::CsvOptions csv;
  if (a.has("missing-abduction")) {
    csv.allow_missing_abduction = true;
    csv.missing_abduction_value = a.number<double>("missing-abduction", 0.5);
    if (!(csv.missing_abduction_value >= 0.0 && csv.missing_abduction_value <= 1.0)) {
      throw hr::cli::UsageError("--missing-abduction must be in [0, 1]");
    }
  }
  return csv;
}

int run_train(int argc, char** argv) {
  hr::cli::Args a(argc, argv, 1, {"config", "out", "epochs", "seed", "context", "metrics", "plots", "missing-abduction"},
                  {"data", "test-data"}, {"quiet"});
  nlohmann::json cfg_json = nlohmann::json::object();
  std::string cfg_name = "defaults";
  if (a.has("config")) {
    cfg_name = a.get("config");
    const std::string text = hr::read_file(cfg_name);
    try {
      cfg_json = nlohmann::json::parse(text);
    } catch (const nlohmann::json::parse_error& e) {
      throw hr::ConfigError(cfg_name + ": not valid JSON (at byte " + std::to_string(e.byte) + ")");
    } catch (const nlohmann::json::exception& e) {  // e.g. a number too large for a double
      throw hr::ConfigError(cfg_name + ": not usable JSON: " + e.what());
    }
    if (!cfg_json.is_object()) throw hr::ConfigError(cfg_name + ": expected a JSON object");
  }
  // Flags override the config's values.
  if (a.has("epochs")) cfg_json["training"]["epochs"] = a.number<int>("epochs", 0);
  if (a.has("seed")) cfg_json["training"]["seed"] = a.number<std::uint64_t>("seed", 0);
  if (a.has("context")) cfg_json["data"]["context"] = a.number<int>("context", 1);
  const hr::TrainConfig config = hr::TrainConfig::from_json(cfg_json, cfg_name);
  const auto data = a.list("data");
  const auto test_data = a.list("test-data");
  if (data.empty()) throw hr::cli::UsageError("missing required option --data");
  const std::string out = a.require("out");

  hr::CsvOptions csv = csv_options(a);
  csv.input_tolerance = config.input_tolerance;
  const auto train = hr::load_recordings(data, csv);
  const auto test = test_data.empty() ? std::vector<hr::Recording>{} : hr::load_recordings(test_data, csv);
  for (const auto& r : train) {
    for (const auto& w : r.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  }
  long rows = 0;
  for (const auto& r : train) rows += r.rows();
  std::printf("training %s on %zu file(s), %ld rows, fingers %s, context %d, %d epochs%s\n",
              config.model.value("type", "fcnn").c_str(), train.size(), rows,
              train.front().layout.letters().c_str(), config.context, config.epochs,
              test.empty() ? "" : ", by-file test set");
  const bool quiet = a.has("quiet");
  hr::TrainOptions opts;
  opts.out_path = out;
  opts.train_paths = data;
  opts.test_paths = test_data;
  opts.progress = [quiet](const hr::EpochRecord& r, int total) {
    if (quiet && r.epoch != total && r.epoch % 50 != 0) return;
    std::printf("epoch %4d/%d  lr %.2e  train %.5f  %s %.5f%s  %.3f s  ETA %s\n", r.epoch, total, r.lr,
                r.train_loss, "val", r.val_loss, r.improved ? " *" : "  ", r.epoch_seconds,
                fmt_seconds(r.eta_seconds).c_str());
    std::fflush(stdout);
  };
  const hr::TrainResult res = hr::train_model(config, train, test, opts);
  std::printf("done: best epoch %d, %.4f s per epoch (training only); model written to %s\n",
              res.metrics["best_epoch"].get<int>(), res.metrics["s_per_epoch"].get<double>(), out.c_str());
  std::printf("test figures (%s split, %ld training rows):\n", res.metrics["split"].get<std::string>().c_str(),
              res.metrics["train_rows"].get<long>());
  print_figures(res.metrics);
  write_metrics(a.get("metrics"), res.metrics);
  if (a.has("plots")) write_plots(a.get("plots"), res.metrics);
  return 0;
}

int run_eval(int argc, char** argv) {
  hr::cli::Args a(argc, argv, 2, {"model", "metrics", "plots", "filter", "missing-abduction"}, {"data"}, {});
  const auto model = hr::load_trained_model(a.require("model"));
  const auto data = a.list("data");
  if (data.empty()) throw hr::cli::UsageError("missing required option --data");
  const auto recs = hr::load_recordings(data, csv_options(a));
  std::printf("evaluating %s\n", model.summary().c_str());
  const nlohmann::json m = hr::evaluate_model(model, recs, a.number<double>("filter", 0.0));
  print_figures(m);
  write_metrics(a.get("metrics"), m);
  if (a.has("plots")) write_plots(a.get("plots"), m);
  return 0;
}

int run_synth(int argc, char** argv) {
  hr::cli::Args a(argc, argv, 2, {"fingers", "rows", "seed", "out"}, {}, {});
  hr::SynthOptions o;
  o.fingers = a.number<int>("fingers", 5);
  o.rows = a.number<long>("rows", 6000);
  o.seed = a.number<std::uint64_t>("seed", 0);
  const std::string out = a.require("out");
  const hr::Recording r = hr::synthesize(o);
  hr::write_recording(out, r);
  std::printf("wrote %ld rows, %d fingers, seed %llu to %s\n", r.rows(), o.fingers,
              static_cast<unsigned long long>(o.seed), out.c_str());
  return 0;
}

int run_suite_cmd(int argc, char** argv) {
  hr::cli::Args a(argc, argv, 2, {"out", "only", "epochs", "ae-epochs", "seed", "report", "title"},
                  {"configs", "data", "test-data"}, {"no-train"});
  hr::SuiteOptions o;
  o.no_train = a.has("no-train");
  o.configs = a.list("configs");
  o.data = a.list("data");
  o.test_data = a.list("test-data");
  if (o.configs.empty()) throw hr::cli::UsageError("missing required option --configs");
  if (o.data.empty()) throw hr::cli::UsageError("missing required option --data");
  o.out_dir = a.require("out");
  o.report_dir = a.get("report");
  o.only = a.get("only");
  o.epochs = a.number<int>("epochs", 0);
  o.ae_epochs = a.number<int>("ae-epochs", 0);
  if (a.has("seed")) o.seed = a.number<std::uint64_t>("seed", 0);
  if (a.has("title")) o.title = a.get("title");
  o.log = [](const std::string& line) {
    std::printf("%s\n", line.c_str());
    std::fflush(stdout);
  };
  const auto runs = hr::run_suite(o);
  const std::string report = hr::write_suite_report(runs, o);
  std::printf("suite: %zu run(s), report written to %s\n", runs.size(), report.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  hr::app::Utf8Args utf8(argc, argv);
  argv = utf8.argv();
  return hr::cli::run_main("handretarget-train", kUsage, argc, argv, [&](const std::string& cmd) {
    if (cmd == "eval") return run_eval(argc, argv);
    if (cmd == "synth") return run_synth(argc, argv);
    if (cmd == "suite") return run_suite_cmd(argc, argv);
    return run_train(argc, argv);
  });
}
