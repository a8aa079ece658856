// handretarget-train: train a model on Unity glove logs, evaluate one, or write synthetic logs.
// Thin: parses flags, calls the library, prints progress and figures. Errors end in one line
// on stderr and a non-zero exit.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "common/cli.h"
#include "common/utf8_args.h"
#include "handretarget/core/cpu.h"
#include "handretarget/core/errors.h"
#include "handretarget/core/paths.h"
#include "handretarget/data/csv.h"
#include "handretarget/data/synthetic.h"
#include "handretarget/io/atomic_file.h"
#include "handretarget/io/model_checkpoint.h"
#include "handretarget/io/model_file.h"
#include "handretarget/io/sha256.h"
#include "handretarget/io/trained_model.h"
#include "handretarget/io/output_paths.h"
#include "handretarget/train/config.h"
#include "handretarget/train/ensemble.h"
#include "handretarget/train/finetune.h"
#include "handretarget/train/suite.h"
#include "handretarget/train/svg_plot.h"
#include "handretarget/train/trainer.h"

namespace hr = handretarget;
namespace fs = std::filesystem;

namespace {

constexpr const char* kFigures =
    R"(Figures: test_mse is the MSE in the encoded, standardised target space (the published figure);
mae_deg is the mean over angles of the per-angle circular MAE in degrees; geod_deg is the mean
over joints of the per-joint mean geodesic angle between predicted and recorded rotations, in
degrees (docs/rotations.md); fingertip_mm and joint_mm are mean position errors on the shared
skeleton (docs/skeleton.md). See docs/metrics.md. Files: docs/reliability.md.)";

// Values of the four commands' options, filled in by CLI11.
struct CsvArgs {
  double missing_abduction = 0.5;
  CLI::Option* missing_abduction_opt = nullptr;
};
struct TrainArgs {
  std::string config, out, metrics, plots;
  std::vector<std::string> data, test_data;
  int epochs = 0, context = 1;
  std::uint64_t seed = 0;
  bool quiet = false;
  CsvArgs csv;
  CLI::Option* seed_opt = nullptr;
  CLI::Option* context_opt = nullptr;
  bool given(const CLI::Option* o) const { return o->count() > 0; }
};
struct EvalArgs {
  std::string metrics, plots;
  std::vector<std::string> models, data;
  double filter = 0.0;
  CsvArgs csv;
};
struct FinetuneArgs {
  std::string model, out, metrics, freeze = "none", validation_mode = "blocks";
  std::vector<std::string> data, base_data;
  hr::FinetuneOptions o;
  bool quiet = false;
  CsvArgs csv;
};
struct PlotArgs {
  std::string table, out;
  hr::LineChartOptions o;
};
struct SynthArgs {
  int fingers = 5;
  long rows = 6000;
  std::uint64_t seed = 0;
  std::string out;
};
struct SuiteArgs {
  hr::SuiteOptions o;
  std::uint64_t seed = 0;
  CLI::Option* seed_opt = nullptr;
};

std::string fmt_seconds(double s) {
  char b[32];
  const long t = static_cast<long>(s + 0.5);
  std::snprintf(b, sizeof b, "%ld:%02ld", t / 60, t % 60);
  return b;
}

// What a run measured, as the figures are printed and plotted: the model's, and the Weart SDK
// blend's on the same rows when training measured it.
struct Figures {
  const hr::HandLayout& layout;
  const hr::ModelFigures& model;
  const hr::AngleMetrics* baseline = nullptr;
  const hr::PoseMetrics* baseline_poses = nullptr;
  const std::vector<hr::EpochRecord>* history = nullptr;
  std::string selection = "validation";  // the loss curve's second series
};

// "Joint1T": a joint as the metrics file names it (its logged columns without the axis letter).
std::string joint_key(const hr::HandLayout& layout, int joint) {
  const std::string c = layout.angle_column(3 * joint);
  return c.substr(0, c.size() - 1);
}

void print_columns(const std::vector<std::pair<std::string, double>>& cells) {
  int k = 0;
  for (const auto& [name, v] : cells) std::printf("    %-10s %7.3f%s", name.c_str(), v, (++k % 3 == 0) ? "\n" : "");
  if (k % 3 != 0) std::printf("\n");
}

void print_figures(const Figures& f) {
  const hr::AngleMetrics& a = f.model.angles;
  const hr::PoseMetrics& p = f.model.poses;
  std::printf("  rows evaluated     %ld\n", a.rows);
  std::printf("  test MSE (scaled)  %.6f\n", f.model.test_mse);
  std::printf("  MAE mean / worst   %.3f / %.3f deg\n", a.mae_deg, a.mae_deg_worst);
  if (!a.geod_deg_per_joint.empty()) {
    std::printf("  geodesic mean / p95 / worst joint  %.3f / %.3f / %.3f deg (%s)\n", a.geod_deg, a.geod_deg_p95,
                a.geod_deg_worst, a.geod_worst_joint >= 0 ? joint_key(f.layout, a.geod_worst_joint).c_str() : "");
  }
  // Not measured when the rows are not consecutive frames (a random split).
  if (!std::isnan(a.smoothness_true_deg) && !std::isnan(a.geod_smoothness_true_deg)) {
    std::printf("  frame-to-frame change, predicted / recorded: Euler %.3f / %.3f deg, geodesic %.3f / %.3f deg\n",
                a.smoothness_pred_deg, a.smoothness_true_deg, a.geod_smoothness_pred_deg, a.geod_smoothness_true_deg);
  }
  if (p.rows > 0) {
    std::printf("  fingertip / joint position error  %.2f / %.2f mm (worst finger %s %.2f mm; docs/skeleton.md)\n",
                p.fingertip_mm, p.joint_mm, f.layout.finger_name(p.fingertip_worst_finger).c_str(),
                p.fingertip_mm_worst);
    std::printf("  implausible poses, predicted / recorded  %.2f%% / %.2f%% of rows\n", 100.0 * p.implausible_pred,
                100.0 * p.implausible_true);
  }
  if (f.baseline != nullptr) {
    std::printf("  baseline (Weart SDK blend) MAE mean / worst  %.3f / %.3f deg, geodesic mean %.3f deg",
                f.baseline->mae_deg, f.baseline->mae_deg_worst, f.baseline->geod_deg);
    if (f.baseline_poses != nullptr && f.baseline_poses->rows > 0) {
      std::printf(", fingertip / joint %.2f / %.2f mm", f.baseline_poses->fingertip_mm, f.baseline_poses->joint_mm);
    }
    std::printf("\n");
  }
  std::printf("  per-angle MAE (deg):\n");
  std::vector<std::pair<std::string, double>> cells;
  for (std::size_t j = 0; j < a.mae_deg_per_angle.size(); ++j) {
    cells.emplace_back(f.layout.angle_column(static_cast<int>(j)), a.mae_deg_per_angle[j]);
  }
  print_columns(cells);
  if (!a.geod_deg_per_joint.empty()) {
    std::printf("  per-joint geodesic error (deg):\n");
    cells.clear();
    for (std::size_t j = 0; j < a.geod_deg_per_joint.size(); ++j) {
      cells.emplace_back(joint_key(f.layout, static_cast<int>(j)), a.geod_deg_per_joint[j]);
    }
    print_columns(cells);
  }
}

// The files --plots DIR writes (write_plots), so that they can be checked before any work.
constexpr const char* kLossCurveSvg = "loss_curve.svg";
constexpr const char* kMaePerJointSvg = "mae_per_joint.svg";
constexpr const char* kGeodesicPerJointSvg = "geodesic_per_joint.svg";
constexpr const char* kPositionPerFingerSvg = "position_per_finger.svg";

void add_plot_outputs(const std::string& plots, std::vector<hr::PathArg>& outputs) {
  if (plots.empty()) return;
  for (const char* f : {kLossCurveSvg, kMaePerJointSvg, kGeodesicPerJointSvg, kPositionPerFingerSvg}) {
    outputs.push_back({"--plots", hr::utf8_name(hr::utf8_path(plots) / f)});
  }
}

void add_inputs(const std::string& option, const std::vector<std::string>& paths, std::vector<hr::PathArg>& out) {
  for (const auto& p : paths) out.push_back({option, p});
}

// Before reading anything: no output may be an input or another output, and where the outputs
// go must be writable now, not only after training has finished. files: the output file
// options given; plots: the --plots directory, or empty.
void check_paths(const std::vector<hr::PathArg>& inputs, std::vector<hr::PathArg> files, const std::string& plots) {
  std::erase_if(files, [](const hr::PathArg& f) { return f.path.empty(); });
  std::vector<hr::PathArg> outputs = files;
  add_plot_outputs(plots, outputs);
  hr::require_distinct_outputs(inputs, outputs);
  for (const auto& f : files) hr::check_output_file(f);
  if (!plots.empty()) hr::check_output_directory({"--plots", plots});
  // The plots' files where the directory exists: none may be a FIFO or a device.
  std::error_code ec;
  for (std::size_t i = files.size(); i < outputs.size(); ++i) {
    if (fs::exists(fs::symlink_status(hr::utf8_path(outputs[i].path), ec))) hr::check_output_file(outputs[i]);
  }
}

void write_plots(const std::string& dir, const Figures& f) {
  fs::create_directories(hr::utf8_path(dir));
  if (f.history != nullptr) {
    hr::Series tr{"train loss", {}, {}}, va{f.selection + " loss", {}, {}};
    for (const hr::EpochRecord& h : *f.history) {
      tr.x.push_back(h.epoch);
      tr.y.push_back(h.train_loss);
      va.x.push_back(h.epoch);
      va.y.push_back(h.val_loss);
    }
    hr::write_file_atomically(hr::utf8_name(hr::utf8_path(dir) / kLossCurveSvg),
                              hr::line_chart_svg({tr, va}, {"Loss per epoch", "epoch", "loss (scaled space)", true}));
  }
  const hr::AngleMetrics& a = f.model.angles;
  std::vector<std::vector<double>> values{a.mae_deg_per_angle};
  std::vector<std::string> series{"model"};
  if (f.baseline != nullptr) {
    values.push_back(f.baseline->mae_deg_per_angle);
    series.push_back("Weart SDK blend");
  }
  hr::write_file_atomically(hr::utf8_name(hr::utf8_path(dir) / kMaePerJointSvg),
                            hr::bar_chart_svg(f.layout.angle_columns(), series, values,
                                              {"Per-angle MAE on the test rows", "MAE (deg)"}));
  if (!a.geod_deg_per_joint.empty()) {
    std::vector<std::string> joints;
    for (std::size_t j = 0; j < a.geod_deg_per_joint.size(); ++j) {
      joints.push_back(joint_key(f.layout, static_cast<int>(j)));
    }
    std::vector<std::vector<double>> geod{a.geod_deg_per_joint};
    if (f.baseline != nullptr) geod.push_back(f.baseline->geod_deg_per_joint);
    hr::write_file_atomically(hr::utf8_name(hr::utf8_path(dir) / kGeodesicPerJointSvg),
                              hr::bar_chart_svg(joints, series, geod,
                                                {"Per-joint geodesic error on the test rows", "geodesic error (deg)"}));
  }
  if (f.model.poses.rows > 0) {
    // Fingertip and joint error side by side per finger, for the model and the baseline.
    std::vector<std::string> fingers;
    for (int k = 0; k < f.layout.n_fingers(); ++k) fingers.push_back(f.layout.finger_name(k));
    std::vector<std::vector<double>> mm{f.model.poses.fingertip_mm_per_finger, f.model.poses.joint_mm_per_finger};
    std::vector<std::string> mm_series{"model fingertip", "model joints"};
    if (f.baseline_poses != nullptr && f.baseline_poses->rows > 0) {
      mm.push_back(f.baseline_poses->fingertip_mm_per_finger);
      mm.push_back(f.baseline_poses->joint_mm_per_finger);
      mm_series.push_back("Weart SDK blend fingertip");
      mm_series.push_back("Weart SDK blend joints");
    }
    hr::write_file_atomically((fs::path(dir) / kPositionPerFingerSvg).string(),
                              hr::bar_chart_svg(fingers, mm_series, mm,
                                                {"Per-finger position error on the test rows (docs/skeleton.md)",
                                                 "mean distance (mm)"}));
  }
}

void write_metrics(const std::string& path, const nlohmann::json& m) {
  if (!path.empty()) hr::write_file_atomically(path, m.dump(1) + "\n");
}

void add_missing_abduction(CLI::App& cmd, CsvArgs& a) {
  a.missing_abduction_opt =
      cmd.add_option("--missing-abduction", a.missing_abduction,
                     "load old 3-input logs with ThumbAbduction fixed at V (a warning says so)")
          ->type_name("V")
          ->transform(hr::cli::in_range(0.0, 1.0));
}

hr::CsvOptions csv_options(const CsvArgs& a) {
  hr::CsvOptions csv;
  if (a.missing_abduction_opt->count() > 0) {
    csv.allow_missing_abduction = true;
    csv.missing_abduction_value = a.missing_abduction;
  }
  return csv;
}

int run_train(const TrainArgs& a) {
  {
    std::vector<hr::PathArg> inputs;
    if (!a.config.empty()) inputs.push_back({"--config", a.config});
    add_inputs("--data", a.data, inputs);
    add_inputs("--test-data", a.test_data, inputs);
    // The checkpoint OUT.partial is an output too (io/model_checkpoint.h).
    check_paths(inputs, {{"--out", a.out}, {"--out", hr::partial_model_path(a.out)}, {"--metrics", a.metrics}},
                a.plots);
  }
  nlohmann::json cfg_json = nlohmann::json::object();
  std::string cfg_name = "defaults";
  if (!a.config.empty()) {
    cfg_name = a.config;
    cfg_json = hr::parse_json(hr::read_file(cfg_name, hr::kConfigReadLimit), cfg_name);
    if (!cfg_json.is_object()) throw hr::ConfigError(cfg_name + ": expected a JSON object");
  }
  // Flags override the config's values.
  if (a.epochs > 0) cfg_json["training"]["epochs"] = a.epochs;
  if (a.given(a.seed_opt)) cfg_json["training"]["seed"] = a.seed;
  if (a.given(a.context_opt)) cfg_json["data"]["context"] = a.context;
  const hr::TrainConfig config = hr::TrainConfig::from_json(cfg_json, cfg_name);
  // With --test-data those files are the test rows, so the config's own test split does nothing.
  // The shipped configs set it (they serve both uses): a note, not a refusal.
  if (const auto split = cfg_json.find("split"); !a.test_data.empty() && split != cfg_json.end() && split->is_object()) {
    std::string unused;
    for (const char* key : {"mode", "test_fraction"}) {
      if (split->contains(key)) unused += (unused.empty() ? "split." : " and split.") + std::string(key);
    }
    if (!unused.empty()) {
      std::fprintf(stderr, "note: %s: %s not used: the --test-data files are the test rows (a by-file split)\n",
                   cfg_name.c_str(), unused.c_str());
    }
  }

  hr::CsvOptions csv = csv_options(a.csv);
  csv.input_tolerance = config.input_tolerance;
  const auto train = hr::load_recordings(a.data, csv);
  const auto test = a.test_data.empty() ? std::vector<hr::Recording>{} : hr::load_recordings(a.test_data, csv);
  for (const auto& r : train) {
    for (const auto& w : r.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  }
  long rows = 0;
  for (const auto& r : train) rows += r.rows();
  // model.type as given: make_model checks it later, so it may be anything here, of any size.
  const auto type = config.model.find("type");
  const std::string kind = type == config.model.end()                                   ? "fcnn"
                           : type->is_string() && type->get_ref<const std::string&>().size() <= 40 ? type->get<std::string>()
                                                                                    : hr::json_excerpt(*type, 40);
  std::printf("training %s on %zu file(s), %ld rows, fingers %s, context %d, %d epochs%s; %d thread(s), cpu %s\n",
              kind.c_str(), train.size(), rows,
              train.front().layout.letters().c_str(), config.context, config.epochs,
              test.empty() ? "" : ", by-file test set", config.threads, hr::cpu::describe().c_str());
  const bool quiet = a.quiet;
  hr::TrainOptions opts;
  opts.out_path = a.out;
  opts.train_paths = a.data;
  opts.test_paths = a.test_data;
  opts.progress = [quiet](const hr::EpochRecord& r, int total) {
    if (quiet && r.epoch != total && r.epoch % 50 != 0) return;
    std::printf("epoch %4d/%d  lr %.2e  train %.5f  %s %.5f%s  %.3f s  ETA %s\n", r.epoch, total, r.lr,
                r.train_loss, "val", r.val_loss, r.improved ? " *" : "  ", r.epoch_seconds,
                fmt_seconds(r.eta_seconds).c_str());
    std::fflush(stdout);
  };
  const hr::TrainResult res = hr::train_model(config, train, test, opts);
  const hr::TrainReport& r = res.report;
  std::printf("done: best epoch %d, %.4f s per epoch (training only); model written to %s\n", r.best_epoch,
              r.s_per_epoch, a.out.c_str());
  std::printf("test figures (%s split, %ld training rows):\n", hr::enum_name(r.split, hr::kSplitModeNames),
              r.train_rows);
  const Figures figures{res.model.layout, r.test, &r.baseline, &r.baseline_poses, &r.history,
                        hr::enum_name(r.selection, hr::kSelectionNames)};
  print_figures(figures);
  write_metrics(a.metrics, res.metrics);
  if (!a.plots.empty()) write_plots(a.plots, figures);
  return 0;
}

int run_eval(const EvalArgs& a) {
  {
    std::vector<hr::PathArg> inputs;
    add_inputs("--model", a.models, inputs);
    add_inputs("--data", a.data, inputs);
    check_paths(inputs, {{"--metrics", a.metrics}}, a.plots);
  }
  std::vector<hr::TrainedModel> models;
  for (const auto& path : a.models) {
    models.push_back(hr::load_trained_model(path));
    if (!hr::is_complete_model(models.back())) {
      std::fprintf(stderr, "warning: %s is an unfinished training run's checkpoint (complete: false)\n",
                   path.c_str());
    }
  }
  const auto recs = hr::load_recordings(a.data, csv_options(a.csv));
  hr::EvalReport report;
  if (models.size() == 1) {
    std::printf("evaluating %s\n", models.front().summary().c_str());
    report = hr::evaluation_report(models.front(), recs, a.filter);
  } else {
    std::printf("evaluating the chordal-mean ensemble of %zu models, the first %s\n", models.size(),
                models.front().summary().c_str());
    std::vector<const hr::TrainedModel*> members;
    for (const auto& model : models) members.push_back(&model);
    report = hr::ensemble_evaluation_report(members, a.models, recs, a.filter);
  }
  const hr::HandLayout& layout = models.front().layout;
  const Figures figures{layout, report.figures};
  print_figures(figures);
  write_metrics(a.metrics, report.to_json(layout));
  if (!a.plots.empty()) write_plots(a.plots, figures);
  return 0;
}

int run_finetune(FinetuneArgs& a) {
  {
    std::vector<hr::PathArg> inputs = {{"--model", a.model}};
    add_inputs("--data", a.data, inputs);
    add_inputs("--base-data", a.base_data, inputs);
    check_paths(inputs, {{"--out", a.out}, {"--out", hr::partial_model_path(a.out)}, {"--metrics", a.metrics}}, "");
  }
  // Read once: the lineage hashes the bytes loaded, which a pipe could not give twice.
  const std::string base_bytes = hr::read_model_file(a.model);
  hr::TrainedModel base = hr::parse_trained_model(base_bytes, a.model);
  hr::require_complete_model(base, a.model, "fine-tune a finished model");
  a.o.base_sha256 = hr::sha256_hex(base_bytes);
  a.o.base_bytes = base_bytes.size();
  const auto data = hr::load_recordings(a.data, csv_options(a.csv));
  for (const auto& r : data) {
    for (const auto& w : r.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  }
  hr::FinetuneOptions& o = a.o;
  if (!a.base_data.empty()) {
    o.base_data = hr::load_recordings(a.base_data, csv_options(a.csv));
    o.base_data_paths = a.base_data;
  }
  o.freeze = a.freeze == "heads-only" ? hr::Freeze::kHeadsOnly : hr::Freeze::kNone;
  o.validation = a.validation_mode == "tail" ? hr::FinetuneValidation::kTail : hr::FinetuneValidation::kBlocks;
  o.out_path = a.out;
  o.base_path = a.model;
  o.data_paths = a.data;
  const bool quiet = a.quiet;
  o.progress = [quiet](const hr::EpochRecord& r, int total) {
    if (quiet && r.epoch != total && r.epoch % 50 != 0) return;
    std::printf("epoch %4d/%d  lr %.2e  train %.5f  val %.5f%s  %.3f s\n", r.epoch, total, r.lr, r.train_loss,
                r.val_loss, r.improved ? " *" : "  ", r.epoch_seconds);
    std::fflush(stdout);
  };
  std::printf("fine-tuning %s on %zu file(s), %d epochs, lr %g, freeze %s, rehearsal %g, l2sp %g, min gain %g\n",
              base.summary().c_str(), data.size(), o.epochs, o.lr, a.freeze.c_str(), o.rehearsal, o.l2sp, o.min_gain);
  const hr::FinetuneResult res = hr::finetune_model(std::move(base), data, o);
  const hr::FinetuneReport& r = res.report;
  std::printf("done in %.1f s: %ld training rows, %ld validation rows (%g of each file, %s), %zu trained "
              "parameters; best epoch %d, blend weight %g%s; model written to %s\n",
              r.seconds, r.train_rows, r.validation_rows, o.validation_fraction, a.validation_mode.c_str(),
              r.trained_parameters, r.best_epoch, r.blend_weight,
              r.blend_weight == 0.0 ? " (not clearly better than the base on validation: the base weights are kept)"
                                    : "",
              a.out.c_str());
  std::printf("  validation geodesic mean: base %.3f deg -> fine-tuned %.3f deg; MAE %.3f -> %.3f deg\n",
              r.base_validation.geod_deg, r.validation.geod_deg, r.base_validation.mae_deg, r.validation.mae_deg);
  write_metrics(a.metrics, r.to_json(res.model.layout));
  return 0;
}

// A line chart of a small numeric table: the first column is x, every other column one series.
int run_plot(const PlotArgs& a) {
  check_paths({{"--table", a.table}}, {{"--out", a.out}}, "");
  const std::string text = hr::read_file(a.table, hr::kCsvReadLimit);
  std::vector<hr::Series> series;
  std::size_t pos = 0;
  long line = 0;
  while (pos < text.size()) {
    std::size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) nl = text.size();
    std::string row = text.substr(pos, nl - pos);
    pos = nl + 1;
    ++line;
    if (!row.empty() && row.back() == '\r') row.pop_back();
    if (row.empty()) continue;
    std::vector<std::string> cells;
    for (std::size_t s = 0;;) {
      const std::size_t c = row.find(',', s);
      cells.push_back(row.substr(s, c == std::string::npos ? std::string::npos : c - s));
      if (c == std::string::npos) break;
      s = c + 1;
    }
    const std::string where = a.table + ":" + std::to_string(line) + ": ";
    if (series.empty() && line == 1) {
      if (cells.size() < 2) throw hr::ParseError(where + "the header needs an x column and at least one series");
      for (std::size_t c = 1; c < cells.size(); ++c) series.push_back({cells[c], {}, {}});
      continue;
    }
    if (cells.size() != series.size() + 1) {
      throw hr::ParseError(where + "expected " + std::to_string(series.size() + 1) + " cells as in the header, got " +
                           std::to_string(cells.size()));
    }
    std::vector<double> v(cells.size());
    for (std::size_t c = 0; c < cells.size(); ++c) {
      std::size_t used = 0;
      try {
        v[c] = std::stod(cells[c], &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != cells[c].size()) {
        throw hr::ParseError(where + "column " + std::to_string(c + 1) + ": expected a number, got '" + cells[c] + "'");
      }
    }
    for (std::size_t c = 0; c < series.size(); ++c) {
      series[c].x.push_back(v[0]);
      series[c].y.push_back(v[c + 1]);
    }
  }
  if (series.empty() || series.front().x.empty()) throw hr::ParseError(a.table + ": no data rows");
  hr::write_file_atomically(a.out, hr::line_chart_svg(series, a.o));
  std::printf("wrote %s: %zu series of %zu points\n", a.out.c_str(), series.size(), series.front().x.size());
  return 0;
}

int run_synth(const SynthArgs& a) {
  hr::check_output_file({"--out", a.out});
  hr::SynthOptions o;
  o.fingers = a.fingers;
  o.rows = a.rows;
  o.seed = a.seed;
  const hr::Recording r = hr::synthesize(o);
  hr::write_recording(a.out, r);
  std::printf("wrote %ld rows, %d fingers, seed %llu to %s\n", r.rows(), o.fingers,
              static_cast<unsigned long long>(o.seed), a.out.c_str());
  return 0;
}

int run_suite_cmd(SuiteArgs& a) {
  hr::SuiteOptions& o = a.o;
  if (a.seed_opt->count() > 0) o.seed = a.seed;
  o.log = [](const std::string& line) {
    std::printf("%s\n", line.c_str());
    std::fflush(stdout);
  };
  const auto runs = hr::run_suite(o);
  const std::string report = hr::write_suite_report(runs, o);
  std::printf("suite: %zu run(s), report written to %s\n", runs.size(), report.c_str());
  return 0;
}

// Ranges of the numeric options (the config's own checks apply on top: docs/reliability.md).
constexpr int kMaxEpochs = 1'000'000;
constexpr long kMaxSynthRows = 10'000'000;  // 45 angles + 5 columns: about 4 GB of doubles
constexpr std::uint64_t kMaxSeed = std::numeric_limits<std::uint64_t>::max();

void define_train(CLI::App& cmd, TrainArgs& a) {
  cmd.add_option("--config", a.config, "training config (JSON, docs/architecture.md); defaults without it")
      ->type_name("FILE");
  cmd.add_option("--data", a.data, "training recordings (Unity logger CSV)")->required()->type_name("A.csv");
  cmd.add_option("--out", a.out, "the model file, written when training finishes (MODEL.partial until then)")
      ->required()
      ->type_name("MODEL");
  cmd.add_option("--test-data", a.test_data, "by-file test set; without it the config's split applies")
      ->type_name("C.csv");
  cmd.add_option("--epochs", a.epochs, "override training.epochs")
      ->type_name("N")
      ->transform(hr::cli::in_range(1, kMaxEpochs));
  a.seed_opt = cmd.add_option("--seed", a.seed, "override training.seed")->type_name("S")->transform(
      hr::cli::in_range<std::uint64_t>(0, kMaxSeed));
  a.context_opt = cmd.add_option("--context", a.context, "override data.context (frames the model sees)")
                      ->type_name("T")
                      ->transform(hr::cli::in_range(1, 256));
  cmd.add_option("--metrics", a.metrics, "write the test figures as JSON here")->type_name("OUT.json");
  cmd.add_option("--plots", a.plots, "write SVG charts into this directory")->type_name("DIR");
  cmd.add_flag("--quiet", a.quiet, "print every 50th epoch only");
  add_missing_abduction(cmd, a.csv);
}

void define_eval(CLI::App& cmd, EvalArgs& a) {
  cmd.add_option("--model", a.models,
                 "the model file; several: their ensemble, averaged per joint in rotation space (chordal mean)")
      ->required()
      ->type_name("MODEL");
  cmd.add_option("--data", a.data, "recordings to evaluate on (every row)")->required()->type_name("C.csv");
  cmd.add_option("--metrics", a.metrics, "write the figures as JSON here")->type_name("OUT.json");
  cmd.add_option("--plots", a.plots, "write SVG charts into this directory")->type_name("DIR");
  cmd.add_option("--filter", a.filter, "drop rows beyond this z-score first (0: no outlier filter)")
      ->type_name("Z")
      ->transform(hr::cli::in_range(0.0, 1e6));
  add_missing_abduction(cmd, a.csv);
}

void define_finetune(CLI::App& cmd, FinetuneArgs& a) {
  cmd.add_option("--model", a.model, "the base model file")->required()->type_name("BASE.hrm");
  cmd.add_option("--data", a.data, "the new recordings (Unity logger CSV)")->required()->type_name("NEW.csv");
  cmd.add_option("--out", a.out, "the fine-tuned model, written at the end (OUT.partial until then)")
      ->required()
      ->type_name("TUNED.hrm");
  cmd.add_option("--epochs", a.o.epochs, "epochs over the new training rows")
      ->capture_default_str()
      ->type_name("N")
      ->transform(hr::cli::in_range(1, kMaxEpochs));
  cmd.add_option("--lr", a.o.lr, "Adam learning rate")
      ->capture_default_str()
      ->type_name("X")
      ->transform(hr::cli::in_range(1e-8, 1.0));
  cmd.add_option("--freeze", a.freeze, "none: train every weight; heads-only: only the output layer(s)")
      ->capture_default_str()
      ->check(CLI::IsMember({"none", "heads-only"}));
  cmd.add_option("--validation", a.o.validation_fraction, "the fraction of each new file validated on")
      ->capture_default_str()
      ->type_name("F")
      ->transform(hr::cli::in_range(0.01, 0.9));
  cmd.add_option("--validation-mode", a.validation_mode,
                 "blocks: time blocks spread over each file; tail: the last rows of each file")
      ->capture_default_str()
      ->check(CLI::IsMember({"blocks", "tail"}));
  cmd.add_option("--validation-block", a.o.validation_block_rows, "rows per validation time block (blocks mode)")
      ->capture_default_str()
      ->type_name("N")
      ->transform(hr::cli::in_range(1L, 1000000L));
  cmd.add_option("--rehearsal", a.o.rehearsal,
                 "rehearsal rows per new row in every batch (the base's own predictions, and --base-data); 0: none")
      ->capture_default_str()
      ->type_name("R")
      ->transform(hr::cli::in_range(0.0, 100.0));
  cmd.add_option("--distill-rows", a.o.distill_rows,
                 "glove inputs spread over [0, 1] labelled by the base model, in the rehearsal pool")
      ->capture_default_str()
      ->type_name("N")
      ->transform(hr::cli::in_range(0L, 10000000L));
  cmd.add_option("--base-data", a.base_data, "recordings the base was trained on, added to the rehearsal pool")
      ->type_name("BASE.csv");
  cmd.add_option("--l2sp", a.o.l2sp, "L2-SP strength: a penalty on the squared distance to the base weights")
      ->capture_default_str()
      ->type_name("A")
      ->transform(hr::cli::in_range(0.0, 1e6));
  cmd.add_option("--keep-norm-statistics", a.o.keep_norm_statistics,
                 "true: keep the base's BatchNorm running statistics; false: they follow the new rows")
      ->capture_default_str()
      ->type_name("BOOL");
  cmd.add_option("--min-gain", a.o.min_gain,
                 "keep the tuned model only if its validation loss is this fraction below the base's")
      ->capture_default_str()
      ->type_name("G")
      ->transform(hr::cli::in_range(0.0, 0.99));
  cmd.add_option("--blend", a.o.blend_weights,
                 "weights w in (0, 1] of base + w (tuned - base) the guard tries on validation")
      ->capture_default_str()
      ->type_name("W")
      ->delimiter(',')
      ->transform(hr::cli::in_range(1e-6, 1.0));
  cmd.add_option("--seed", a.o.seed, "batch order")->capture_default_str()->transform(
      hr::cli::in_range<std::uint64_t>(0, kMaxSeed));
  cmd.add_option("--metrics", a.metrics, "write the validation figures and loss curve as JSON here")
      ->type_name("OUT.json");
  cmd.add_flag("--quiet", a.quiet, "print every 50th epoch only");
  add_missing_abduction(cmd, a.csv);
}

void define_plot(CLI::App& cmd, PlotArgs& a) {
  cmd.add_option("--table", a.table, "CSV: a header, then rows of numbers; column 1 is x, each other a series")
      ->required()
      ->type_name("T.csv");
  cmd.add_option("--out", a.out, "the SVG file to write (never the table)")->required()->type_name("PLOT.svg");
  cmd.add_option("--title", a.o.title, "chart title")->type_name("TEXT");
  cmd.add_option("--x-label", a.o.x_label, "x axis label")->type_name("TEXT");
  cmd.add_option("--y-label", a.o.y_label, "y axis label")->type_name("TEXT");
}

void define_synth(CLI::App& cmd, SynthArgs& a) {
  cmd.add_option("--fingers", a.fingers, "3 (TIM) or 5 (TIMRP)")->capture_default_str()->check(CLI::IsMember({3, 5}));
  cmd.add_option("--rows", a.rows, "rows to write")
      ->capture_default_str()
      ->transform(hr::cli::in_range(1L, kMaxSynthRows));
  cmd.add_option("--seed", a.seed, "generator seed")->capture_default_str()->transform(
      hr::cli::in_range<std::uint64_t>(0, kMaxSeed));
  cmd.add_option("--out", a.out, "the CSV file to write")->required()->type_name("FILE.csv");
}

void define_suite(CLI::App& cmd, SuiteArgs& a) {
  hr::SuiteOptions& o = a.o;
  cmd.add_option("--configs", o.configs, "config files, or directories of them (one run each)")
      ->required()
      ->type_name("DIR|FILE.json");
  cmd.add_option("--data", o.data, "training recordings")->required()->type_name("A.csv");
  cmd.add_option("--out", o.out_dir, "one directory per run: model.hrm, metrics.json, loss_curve.svg")
      ->required()
      ->type_name("DIR");
  cmd.add_option("--test-data", o.test_data, "by-file test set")->type_name("C.csv");
  cmd.add_option("--only", o.only, "runs whose name matches (glob with * and ?, else a substring)")
      ->type_name("PATTERN");
  cmd.add_option("--epochs", o.epochs, "override training.epochs")
      ->type_name("N")
      ->transform(hr::cli::in_range(1, kMaxEpochs));
  cmd.add_option("--ae-epochs", o.ae_epochs, "override synergy.autoencoder.epochs")
      ->type_name("N")
      ->transform(hr::cli::in_range(1, kMaxEpochs));
  a.seed_opt = cmd.add_option("--seed", a.seed, "override training.seed")->type_name("S")->transform(
      hr::cli::in_range<std::uint64_t>(0, kMaxSeed));
  cmd.add_option("--report", o.report_dir, "where report.md and its SVGs go (default: --out)")->type_name("DIR");
  cmd.add_option("--title", o.title, "the report's title")->type_name("TEXT");
  cmd.add_flag("--no-train", o.no_train, "only report the runs whose metrics exist");
}

}  // namespace

int main(int argc, char** argv) {
  hr::app::Utf8Args utf8(argc, argv);
  argv = utf8.argv();
  CLI::App app("handretarget-train: learn glove inputs -> hand joint angles", "handretarget-train");
  app.require_subcommand(1);
  TrainArgs train_args;
  EvalArgs eval_args;
  SynthArgs synth_args;
  SuiteArgs suite_args;
  FinetuneArgs finetune_args;
  PlotArgs plot_args;
  CLI::App* train = hr::cli::add_command(
      app, "train", "train a model (the default: 'handretarget-train --data ...' trains)",
      "With --test-data those files are the test set (by-file split); otherwise the config's split applies.\n"
      "The best epoch so far is written to MODEL.partial as training goes; MODEL itself only when training\n"
      "finishes (then MODEL.partial is removed), so a killed run leaves the previous MODEL as it was.");
  define_train(*train, train_args);
  CLI::App* eval = hr::cli::add_command(
      app, "eval", "evaluate a saved model on every row of some recordings",
      "No outlier filter unless --filter Z. An unfinished model (MODEL.partial) is evaluated with a warning.");
  define_eval(*eval, eval_args);
  CLI::App* finetune = hr::cli::add_command(
      app, "finetune", "adapt a trained model to new recordings (a new session or user)",
      "Keeps the base model's preprocessing (encoding, scaler, synergy transforms) exactly; validates on the last\n"
      "part of each new file in time order; keeps the best epoch (the base model itself counts as epoch 0); the\n"
      "model header records the base model's and the new files' SHA-256 (docs/adaptation.md). OUT is written at\n"
      "the end, OUT.partial until then; no output may be an input.");
  define_finetune(*finetune, finetune_args);
  CLI::App* plot = hr::cli::add_command(app, "plot", "draw a line chart (SVG) of a small numeric CSV table",
                                        "The project's chart code (train/svg_plot.h), for study scripts.");
  define_plot(*plot, plot_args);
  CLI::App* synth = hr::cli::add_command(
      app, "synth", "write synthetic logs in the Unity logger's format",
      "The hand model and its parameters: docs/synthetic-data.md.");
  define_synth(*synth, synth_args);
  CLI::App* suite = hr::cli::add_command(
      app, "suite", "run the experiment suite and write its report",
      "One run per config (named by the file's stem), skipping runs whose metrics.json exists, then report.md\n"
      "with tables and SVG charts (docs/synergies.md). --no-train only reports the runs that have metrics.");
  define_suite(*suite, suite_args);
  app.footer(kFigures);  // after the subcommands, which would otherwise inherit it

  // "handretarget-train --data ..." is the train command; no arguments print the overview.
  std::vector<const char*> args(argv, argv + argc);
  const std::string first = argc > 1 ? argv[1] : "";
  if (argc == 1 || first == "--help" || first == "-h" || first == "help") {
    std::fputs((app.help() + "\n" + train->help("handretarget-train")).c_str(), stdout);
    return argc == 1 ? 2 : 0;
  }
  if (const int code = hr::cli::check_command(app, argc, argv); code >= 0) return code;
  if (first.rfind("-", 0) == 0) args.insert(args.begin() + 1, "train");
  return hr::cli::run_main(app, static_cast<int>(args.size()), args.data(), [&] {
    if (*eval) return run_eval(eval_args);
    if (*synth) return run_synth(synth_args);
    if (*suite) return run_suite_cmd(suite_args);
    if (*finetune) return run_finetune(finetune_args);
    if (*plot) return run_plot(plot_args);
    return run_train(train_args);
  });
}
