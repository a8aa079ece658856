#include "handretarget/train/suite.h"

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include "handretarget/core/errors.h"
#include "handretarget/core/quote.h"
#include "handretarget/data/csv.h"
#include "handretarget/io/atomic_file.h"
#include "handretarget/io/output_paths.h"
#include "handretarget/train/config.h"
#include "handretarget/train/svg_plot.h"
#include "handretarget/train/trainer.h"

namespace handretarget {

namespace fs = std::filesystem;

namespace {

// The per-angle MAE list of a metrics file: "mae_deg_per_angle", or, in files written before it
// had that name, "mae_deg_per_joint" (a resumed suite reads metrics of earlier runs).
const nlohmann::json& per_angle(const nlohmann::json& metrics) {
  return metrics.contains("mae_deg_per_angle") ? metrics.at("mae_deg_per_angle") : metrics.at("mae_deg_per_joint");
}

bool glob_match(const char* p, const char* s) {
  // Iterative glob with backtracking to the last '*' (linear in practice for short names).
  const char* star = nullptr;
  const char* mark = nullptr;
  while (*s) {
    if (*p == '?' || *p == *s) {
      ++p;
      ++s;
    } else if (*p == '*') {
      star = p++;
      mark = s;
    } else if (star) {
      p = star + 1;
      s = ++mark;
    } else {
      return false;
    }
  }
  while (*p == '*') ++p;
  return *p == 0;
}

nlohmann::json read_json(const std::string& path) { return parse_json(read_file(path, kConfigReadLimit), path); }

std::string fmt(double v, int digits = 4) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

// Sort key of a variant: the paper's order (joints, sin/cos, direct PCA, PCA loss, AE latent,
// AE latent + constraint), larger counts first.
std::pair<int, int> variant_key(const std::string& v) {
  static const std::vector<std::string> kOrder = {"euler-raw", "sincos", "pca-output", "pca-loss", "ae-latent"};
  int rank = static_cast<int>(kOrder.size());
  for (std::size_t i = 0; i < kOrder.size(); ++i) {
    if (v.rfind(kOrder[i], 0) == 0) rank = static_cast<int>(i);
  }
  if (v.find("constraint") != std::string::npos) rank = rank * 2 + 1;
  else rank = rank * 2;
  int number = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (std::isdigit(static_cast<unsigned char>(v[i])) && (i == 0 || v[i - 1] == '-')) {
      number = std::atoi(v.c_str() + i);
      break;
    }
  }
  return {rank, -number};
}

bool variant_less(const std::string& a, const std::string& b) {
  const auto ka = variant_key(a), kb = variant_key(b);
  return ka != kb ? ka < kb : a < b;
}

std::string k_label(const nlohmann::json& m) {
  if (!m.contains("synergy")) return "";
  const auto& s = m["synergy"];
  if (s.contains("components")) return std::to_string(s["components"].get<int>());
  if (s.contains("latent")) return "L=" + std::to_string(s["latent"].get<int>());
  return "";
}

void write_loss_curve(const std::string& path, const std::string& title, const nlohmann::json& m) {
  Series tr{"train loss", {}, {}}, va{m.value("selection", std::string("validation")) + " loss", {}, {}};
  for (const auto& h : m["history"]) {
    tr.x.push_back(h["epoch"]);
    tr.y.push_back(std::max(1e-9, h["train_loss"].get<double>()));
    va.x.push_back(h["epoch"]);
    va.y.push_back(std::max(1e-9, h["val_loss"].get<double>()));
  }
  write_file_atomically(path, line_chart_svg({tr, va}, {title, "epoch", "loss", true}));
}

// The run name's model part: "fcnn" of "fcnn-pca-output-30".
std::string model_of(const std::string& run_name) { return run_name.substr(0, run_name.find('-')); }

// Before any run starts: every file the suite may write for these config files (run_suite and
// write_suite_report use the same names) is checked against its inputs, and the output
// directories must be writable.
void check_suite_paths(const SuiteOptions& o, const std::vector<std::string>& files) {
  std::vector<PathArg> inputs, outputs;
  for (const auto& f : files) inputs.push_back({"--configs", f});
  for (const auto& f : o.data) inputs.push_back({"--data", f});
  for (const auto& f : o.test_data) inputs.push_back({"--test-data", f});
  const std::string report_option = o.report_dir.empty() ? "--out" : "--report";
  const fs::path rdir = o.report_dir.empty() ? o.out_dir : o.report_dir;
  std::set<std::string> models;
  for (const auto& f : files) {
    const std::string name = fs::path(f).stem().string();
    const fs::path dir = fs::path(o.out_dir) / name;
    for (const char* out : {"model.hrm", "model.hrm.partial", "metrics.json", "loss_curve.svg"}) {
      outputs.push_back({"--out", (dir / out).string()});
    }
    outputs.push_back({report_option, (rdir / "svg" / ("loss-" + name + ".svg")).string()});
    models.insert(model_of(name));
  }
  for (const auto& m : models) {
    outputs.push_back({report_option, (rdir / "svg" / ("val-loss-" + m + ".svg")).string()});
    outputs.push_back({report_option, (rdir / "svg" / ("mae-per-angle-" + m + ".svg")).string()});
  }
  outputs.push_back({report_option, (rdir / "svg" / "pca-cumulative-variance.svg").string()});
  outputs.push_back({report_option, (rdir / "report.md").string()});
  require_distinct_outputs(inputs, outputs);
  check_output_directory({"--out", o.out_dir});
  if (!o.report_dir.empty()) check_output_directory({"--report", o.report_dir});
  // Outputs that exist already (a rerun): none may be a FIFO, a device or a directory.
  std::error_code ec;
  for (const PathArg& out : outputs) {
    if (fs::exists(fs::symlink_status(out.path, ec))) check_output_file(out);
  }
}

}  // namespace

bool suite_name_matches(const std::string& name, const std::string& pattern) {
  if (pattern.empty()) return true;
  if (pattern.find_first_of("*?") == std::string::npos) return name.find(pattern) != std::string::npos;
  return glob_match(pattern.c_str(), name.c_str());
}

std::vector<std::string> suite_config_files(const SuiteOptions& o) {
  std::vector<std::string> files;
  for (const auto& c : o.configs) {
    if (fs::is_directory(c)) {
      for (const auto& e : fs::directory_iterator(c)) {
        if (e.is_regular_file() && e.path().extension() == ".json") files.push_back(e.path().string());
      }
    } else if (fs::is_regular_file(c)) {
      files.push_back(c);
    } else {
      throw IoError("suite: --configs " + c + ": no such file or directory");
    }
  }
  std::vector<std::string> out;
  for (const auto& f : files) {
    if (suite_name_matches(fs::path(f).stem().string(), o.only)) out.push_back(f);
  }
  std::sort(out.begin(), out.end(), [](const std::string& a, const std::string& b) {
    return fs::path(a).stem().string() < fs::path(b).stem().string();
  });
  return out;
}

std::vector<SuiteRun> run_suite(const SuiteOptions& o) {
  if (o.out_dir.empty()) throw ConfigError("suite: --out DIR is required");
  if (o.data.empty()) throw ConfigError("suite: --data needs at least one CSV");
  const auto files = suite_config_files(o);
  if (files.empty()) throw ConfigError("suite: no config matches --only " + quote_excerpt(o.only));
  check_suite_paths(o, files);
  auto log = [&](const std::string& s) {
    if (o.log) o.log(s);
  };
  // "[3/12] name: " before each run's line (built by appending: GCC 12's -Wrestrict false
  // positive, bug 105329, fires on a chain of + starting from a literal).
  auto step = [&](int index, const std::string& name) {
    std::string s(1, '[');
    s += std::to_string(index);
    s += '/';
    s += std::to_string(files.size());
    s += "] ";
    s += name;
    s += ": ";
    return s;
  };
  fs::create_directories(o.out_dir);
  std::vector<Recording> train, test;
  bool loaded = false;
  std::vector<SuiteRun> runs;
  int index = 0;
  for (const auto& file : files) {
    ++index;
    SuiteRun run;
    run.name = fs::path(file).stem().string();
    run.config_path = file;
    const auto dash = run.name.find('-');
    run.model = model_of(run.name);
    run.variant = dash == std::string::npos ? run.name : run.name.substr(dash + 1);
    const std::string dir = o.out_dir + "/" + run.name;
    const std::string metrics_path = dir + "/metrics.json";
    if (fs::exists(metrics_path)) {
      run.metrics = read_json(metrics_path);
      run.skipped = true;
      log(step(index, run.name) + "metrics exist, skipped");
      runs.push_back(std::move(run));
      continue;
    }
    if (o.no_train) {
      log(step(index, run.name) + "no metrics, left out (--no-train)");
      continue;
    }
    nlohmann::json cj = read_json(file);
    if (!cj.is_object()) throw ConfigError(file + ": expected a JSON object");
    if (o.epochs > 0) cj["training"]["epochs"] = o.epochs;
    if (o.seed) cj["training"]["seed"] = *o.seed;
    if (o.ae_epochs > 0 && cj.contains("synergy") && cj["synergy"].value("mode", "") == "ae-latent") {
      cj["synergy"]["autoencoder"]["epochs"] = o.ae_epochs;
    }
    const TrainConfig config = TrainConfig::from_json(cj, file);
    if (!loaded) {
      CsvOptions csv;
      csv.input_tolerance = config.input_tolerance;
      train = load_recordings(o.data, csv);
      if (!o.test_data.empty()) test = load_recordings(o.test_data, csv);
      loaded = true;
    }
    fs::create_directories(dir);
    log(step(index, run.name) + "training " +
        std::to_string(config.epochs) + " epochs");
    TrainOptions to;
    to.out_path = dir + "/model.hrm";
    to.train_paths = o.data;
    to.test_paths = o.test_data;
    TrainResult r = train_model(config, train, test, to);
    r.metrics["config_file"] = file;
    write_loss_curve(dir + "/loss_curve.svg", run.name + ": loss per epoch", r.metrics);
    write_file_atomically(metrics_path, r.metrics.dump(1) + "\n");
    log("    test MSE " + fmt(r.metrics["test_mse"].get<double>(), 5) + ", MAE " +
        fmt(r.metrics["mae_deg"].get<double>(), 3) + " deg, " + fmt(r.metrics["s_per_epoch"].get<double>(), 2) +
        " s/epoch");
    run.metrics = std::move(r.metrics);
    runs.push_back(std::move(run));
  }
  return runs;
}

namespace {

// The runs of a report by model and variant, in the report's order (fcnn first, variants by
// variant_less).
struct SuiteIndex {
  std::vector<std::string> models;
  std::vector<std::string> variants;
  std::map<std::pair<std::string, std::string>, const SuiteRun*> by;
};

const SuiteRun* run_at(const std::map<std::pair<std::string, std::string>, const SuiteRun*>& by,
                       const std::string& m, const std::string& v) {
  return by.at({m, v});
}

SuiteIndex index_runs(const std::vector<SuiteRun>& runs) {
  SuiteIndex ix;
  auto& models = ix.models;
  auto& variants = ix.variants;
  auto& by = ix.by;
  for (const auto& r : runs) {
    if (std::find(models.begin(), models.end(), r.model) == models.end()) models.push_back(r.model);
    if (std::find(variants.begin(), variants.end(), r.variant) == variants.end()) variants.push_back(r.variant);
    by[{r.model, r.variant}] = &r;
  }
  std::sort(variants.begin(), variants.end(), variant_less);
  std::sort(models.begin(), models.end(), [](const std::string& a, const std::string& b) {
    return (a == "fcnn") != (b == "fcnn") ? a == "fcnn" : a < b;
  });
  return ix;
}

// The title and what the runs were trained on.
void report_header(std::ostringstream& md, const std::vector<SuiteRun>& runs, const SuiteOptions& o) {
  md << "# " << o.title << "\n\n";
  md << "Generated by `handretarget-train suite` (see docs/synergies.md for the command). ";
  md << "Training data: ";
  for (const auto& d : o.data) md << "`" << fs::path(d).filename().string() << "` ";
  if (!o.test_data.empty()) {
    md << "; by-file test set: ";
    for (const auto& d : o.test_data) md << "`" << fs::path(d).filename().string() << "` ";
  } else {
    md << "; split from each config (random 80/20 unless stated)";
  }
  md << ". Epochs: " << (o.epochs > 0 ? std::to_string(o.epochs) + " (overridden for the suite)" : "from the configs");
  if (o.ae_epochs > 0) md << ", autoencoder pre-training " << o.ae_epochs << " epochs";
  md << ". Best epoch chosen on "
     << (runs.empty() ? std::string("validation") : runs.front().metrics.value("selection", std::string("validation")))
     << "; figures on the test rows.\n\n";
  md << "test MSE is in each run's standardised encoded-target space (euler-raw runs: 1 column per angle, "
        "sin/cos runs: the encoded columns), so compare it within one encoding; MAE (degrees, circular, "
        "mean over angles) compares every run.\n\n";

}

// Tables 2/3 of the paper: each variant's test MSE and MAE per model, and the baseline's MAE.
void report_best_table(std::ostringstream& md, const std::vector<SuiteRun>& runs, const SuiteIndex& ix) {
  const auto& [models, variants, by] = ix;
  md << "## Best test figures per variant\n\n| variant | k |";
  for (const auto& m : models) md << " " << m << " test MSE | " << m << " MAE (deg) |";
  md << "\n|---|---|";
  for (std::size_t i = 0; i < models.size(); ++i) md << "---:|---:|";
  md << "\n";
  for (const auto& v : variants) {
    std::string k;
    for (const auto& m : models) {
      if (by.count({m, v}) && k.empty()) k = k_label(run_at(by, m, v)->metrics);
    }
    md << "| " << v << " | " << k << " |";
    for (const auto& m : models) {
      if (!by.count({m, v})) {
        md << " - | - |";
        continue;
      }
      const auto& mm = run_at(by, m, v)->metrics;
      md << " " << fmt(mm["test_mse"].get<double>(), 5) << " | " << fmt(mm["mae_deg"].get<double>(), 3) << " |";
    }
    md << "\n";
  }
  md << "| Weart SDK blend (baseline) | |";
  for (const auto& m : models) {
    const SuiteRun* any = nullptr;
    for (const auto& r : runs) {
      if (r.model == m) any = &r;
    }
    md << " - | " << (any && any->metrics.contains("baseline") ? fmt(any->metrics["baseline"]["mae_deg"].get<double>(), 3) : "-")
       << " |";
  }
  md << "\n\n";

}

// One row per run, each linking its loss curve (written here).
void report_runs(std::ostringstream& md, const SuiteIndex& ix, const std::string& rdir) {
  const auto& [models, variants, by] = ix;
  md << "## Runs\n\n| run | k | best epoch / epochs | s per epoch | worst angle MAE (deg) | fingertip / joint error (mm) "
        "| train rows | test rows |\n"
        "|---|---|---:|---:|---:|---:|---:|---:|\n";
  for (const auto& m : models) {
    for (const auto& v : variants) {
      if (!by.count({m, v})) continue;
      const auto& r = *run_at(by, m, v);
      const auto& mm = r.metrics;
      md << "| [" << r.name << "](svg/loss-" << r.name << ".svg) | " << k_label(mm) << " | "
         << mm.value("best_epoch", 0) << " / " << mm.value("epochs", 0) << " | " << fmt(mm.value("s_per_epoch", 0.0), 2)
         << " | " << fmt(mm.value("mae_deg_worst", 0.0), 2) << " | "
         // Metrics files written before the skeleton existed have no position figures.
         << (mm.contains("fingertip_mm") ? fmt(mm["fingertip_mm"].get<double>(), 2) + " / " +
                                               fmt(mm["joint_mm"].get<double>(), 2)
                                         : std::string("-"))
         << " | " << mm.value("train_rows", 0L) << " | "
         << mm.value("rows", 0L) << " |\n";
      write_loss_curve(rdir + "/svg/loss-" + r.name + ".svg", r.name + ": loss per epoch", mm);
    }
  }
  md << "\nEach run name links to its loss curve (train loss in the run's own objective; the selection loss is the "
        "configured training.loss in standardised target space for every mode).\n\n";

}

// Each model's variants' selection-loss curves in one chart.
void report_selection_curves(std::ostringstream& md, const SuiteIndex& ix, const std::string& rdir) {
  const auto& [models, variants, by] = ix;
  md << "## Selection-loss curves\n\n";
  for (const auto& m : models) {
    std::vector<Series> series;
    for (const auto& v : variants) {
      if (!by.count({m, v})) continue;
      Series s{v, {}, {}};
      for (const auto& h : run_at(by, m, v)->metrics["history"]) {
        s.x.push_back(h["epoch"]);
        s.y.push_back(std::max(1e-9, h["val_loss"].get<double>()));
      }
      series.push_back(std::move(s));
    }
    const std::string f = "svg/val-loss-" + m + ".svg";
    write_file_atomically(rdir + "/" + f, line_chart_svg(series, {m + ": selection loss per epoch", "epoch",
                                                                  "selection loss (scaled space)", true, 900, 480}));
    md << "![" << m << " selection loss](" << f << ")\n\n";
  }

}

// PCA cumulative explained variance (the same for every PCA run on the same training rows).
void report_pca(std::ostringstream& md, const std::vector<SuiteRun>& runs, const std::string& rdir) {
  const SuiteRun* pca_run = nullptr;
  for (const auto& r : runs) {
    if (r.metrics.contains("synergy") && r.metrics["synergy"].contains("full_variance_ratio")) {
      pca_run = &r;
      break;
    }
  }
  if (pca_run) {
    const auto& s = pca_run->metrics["synergy"];
    const auto ratio = s["full_variance_ratio"].get<std::vector<double>>();
    Series cum{"cumulative explained variance", {}, {}};
    double c = 0;
    for (std::size_t i = 0; i < ratio.size(); ++i) {
      c += ratio[i];
      cum.x.push_back(double(i + 1));
      cum.y.push_back(c);
    }
    write_file_atomically(rdir + "/svg/pca-cumulative-variance.svg",
                          line_chart_svg({cum}, {"PCA of the standardised training targets", "components",
                                                 "cumulative explained variance ratio", false}));
    md << "## PCA: cumulative explained variance\n\nOn the standardised encoded training targets (" << ratio.size()
       << " columns; from run " << pca_run->name << ").\n\n| variance | 90% | 95% | 98% | 99% |\n|---|---:|---:|---:|---:|\n"
       << "| components needed | " << s.value("components_for_90", 0) << " | " << s.value("components_for_95", 0)
       << " | " << s.value("components_for_98", 0) << " | " << s.value("components_for_99", 0) << " |\n\n"
       << "![cumulative explained variance](svg/pca-cumulative-variance.svg)\n\n";
  }

}

// Per-angle MAE: tables and a chart comparing the sin/cos reference with the best other run.
void report_per_angle(std::ostringstream& md, const SuiteIndex& ix, const std::string& rdir) {
  const auto& [models, variants, by] = ix;
  md << "## Per-angle MAE (degrees)\n\n";
  for (const auto& m : models) {
    std::vector<const SuiteRun*> rs;
    for (const auto& v : variants) {
      if (by.count({m, v})) rs.push_back(run_at(by, m, v));
    }
    if (rs.empty()) continue;
    std::vector<std::string> joints;
    for (const auto& e : per_angle(rs.front()->metrics)) joints.push_back(e.contains("angle") ? e["angle"] : e["joint"]);
    md << "### " << m << "\n\n| angle |";
    for (const auto* r : rs) md << " " << r->variant << " |";
    md << "\n|---|";
    for (std::size_t i = 0; i < rs.size(); ++i) md << "---:|";
    md << "\n";
    for (std::size_t j = 0; j < joints.size(); ++j) {
      md << "| " << joints[j] << " |";
      for (const auto* r : rs) md << " " << fmt(per_angle(r->metrics)[j]["mae_deg"].get<double>(), 2) << " |";
      md << "\n";
    }
    const SuiteRun* ref = by.count({m, "sincos"}) ? run_at(by, m, "sincos") : rs.front();
    const SuiteRun* best = nullptr;
    for (const auto* r : rs) {
      if (r == ref) continue;
      if (!best || r->metrics["mae_deg"].get<double>() < best->metrics["mae_deg"].get<double>()) best = r;
    }
    std::vector<std::string> names{ref->variant};
    std::vector<std::vector<double>> vals(1);
    for (const auto& e : per_angle(ref->metrics)) vals[0].push_back(e["mae_deg"]);
    if (best) {
      names.push_back(best->variant);
      vals.emplace_back();
      for (const auto& e : per_angle(best->metrics)) vals.back().push_back(e["mae_deg"]);
    }
    if (ref->metrics.contains("baseline")) {
      names.push_back("Weart SDK blend");
      vals.emplace_back();
      for (const auto& e : per_angle(ref->metrics["baseline"])) vals.back().push_back(e["mae_deg"]);
    }
    const std::string f = "svg/mae-per-angle-" + m + ".svg";
    write_file_atomically(rdir + "/" + f,
                          bar_chart_svg(joints, names, vals, {m + ": per-angle MAE on the test rows", "MAE (deg)"}));
    md << "\n![" << m << " per-angle MAE](" << f << ")\n\n" << "The chart compares " << ref->variant
       << (best ? " with the best other variant by mean MAE, " + best->variant : std::string()) << ".\n\n";
  }
}

}  // namespace

std::string write_suite_report(const std::vector<SuiteRun>& runs, const SuiteOptions& o) {
  const std::string rdir = o.report_dir.empty() ? o.out_dir : o.report_dir;
  fs::create_directories(rdir + "/svg");
  const SuiteIndex ix = index_runs(runs);
  std::ostringstream md;
  report_header(md, runs, o);
  report_best_table(md, runs, ix);
  report_runs(md, ix, rdir);
  report_selection_curves(md, ix, rdir);
  report_pca(md, runs, rdir);
  report_per_angle(md, ix, rdir);
  const std::string path = rdir + "/report.md";
  write_file_atomically(path, md.str());
  return path;
}

}  // namespace handretarget
