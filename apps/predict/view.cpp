// handretarget-predict view: the data the page shows, computed here with the library (the
// predictions exactly as `csv` makes them, the SDK baseline, the errors), written beside the page
// bundle that the build made with esbuild (apps/predict/viewer). Thin: every figure comes from lib/.
#include "view.h"

#include <charconv>
#include <memory>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <system_error>

#include "handretarget/core/errors.h"
#include "handretarget/core/file_io.h"
#include "handretarget/data/csv.h"
#include "handretarget/data/rotation.h"
#include "handretarget/data/skeleton.h"
#include "handretarget/export/onnx_export.h"
#include "handretarget/io/output_paths.h"
#include "handretarget/io/sha256.h"
#include "handretarget/serve/glove_inputs.h"
#include "handretarget/train/baseline.h"
#include "handretarget/train/metrics.h"
#include "handretarget/train/pose_metrics.h"

#include "page_server.h"

namespace fs = std::filesystem;

namespace handretarget::app {
namespace {

// Written into DIR first: a directory holding it was made by `view`, so its files may be replaced.
constexpr const char* kMarker = ".handretarget-view";
constexpr const char* kMarkerText = "written by handretarget-predict view; its files here may be replaced by the next view\n";
// The build's bundle (apps/predict/viewer/build.mjs) and what run_view generates.
constexpr const char* kAssetFiles[] = {"index.html", "viewer.js", "ort-wasm.js"};
constexpr const char* kDataFiles[] = {"data.js", "model.js"};
// The real recordings have no TimeStamp: their logger wrote a row every 0.05 s (20 Hz).
constexpr double kDefaultFrameSeconds = 0.05;

fs::path find_assets(const std::string& argv0) {
  std::vector<fs::path> tried;
  if (const char* env = std::getenv("HANDRETARGET_VIEWER_ASSETS"); env != nullptr && *env != '\0') {
    tried.emplace_back(env);
  } else {
    std::error_code ec;
    fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (ec) exe = fs::absolute(argv0, ec);
    const fs::path dir = exe.parent_path();
    tried.push_back(dir / "viewer");                                     // the build tree
    tried.push_back(dir.parent_path() / "share" / "handretarget" / "viewer");  // an install
  }
  for (const auto& d : tried) {
    std::error_code ec;
    if (fs::is_regular_file(d / "viewer.js", ec)) return d;
  }
  std::string where;
  for (const auto& d : tried) where += (where.empty() ? "" : ", ") + d.string();
  throw IoError("view: the page's bundle is not built (looked in " + where +
                "); building it needs node and apps/predict/viewer/node_modules (scripts/install-deps.sh), "
                "or set HANDRETARGET_VIEWER_ASSETS to a built viewer directory");
}

// DIR may be missing, empty, or made by view (it holds the marker); nothing else is touched.
void check_out_dir(const ViewArgs& a) {
  const fs::path dir(a.out);
  std::error_code ec;
  std::vector<PathArg> outputs{{"--out", a.out}};
  for (const char* f : kAssetFiles) outputs.push_back({"--out", (dir / f).string()});
  for (const char* f : kDataFiles) outputs.push_back({"--out", (dir / f).string()});
  outputs.push_back({"--out", (dir / kMarker).string()});
  require_distinct_outputs({{"--model", a.model}, {"--data", a.data}}, outputs);
  check_output_directory({"--out", a.out});
  if (!fs::exists(dir, ec)) return;
  // Every file view writes, before any is: one that is a directory, a FIFO or a device stops
  // the run with the page untouched.
  for (std::size_t i = 1; i < outputs.size(); ++i) check_output_file(outputs[i]);
  if (fs::is_regular_file(dir / kMarker, ec)) return;
  if (!fs::is_empty(dir, ec)) {
    throw ConfigError("view: --out " + a.out +
                      " is a non-empty directory that `view` did not make (no " + kMarker +
                      " in it); refusing to write into it: give a new or empty directory");
  }
}

void append_number(std::string& s, double v) {
  if (!std::isfinite(v)) {
    s += "null";
    return;
  }
  char buf[32];
  // 9 significant digits: a float's value exactly, the file's degrees to far below 1e-3.
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 9);
  s.append(buf, r.ptr);
}

// A matrix as one flat row-major JSON array.
std::string flat_json(const Eigen::MatrixXd& m) {
  std::string s = "[";
  s.reserve(static_cast<std::size_t>(m.size()) * 11 + 2);
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index j = 0; j < m.cols(); ++j) {
      if (i + j > 0) s += ',';
      append_number(s, m(i, j));
    }
  }
  return s + "]";
}

std::string vector_json(const Eigen::VectorXd& v) { return flat_json(v.transpose()); }

std::string base64(const std::string& bytes) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const auto n = (static_cast<unsigned char>(bytes[i]) << 16) | (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                   static_cast<unsigned char>(bytes[i + 2]);
    for (int k = 3; k >= 0; --k) out += kAlphabet[(n >> (6 * k)) & 63];
  }
  if (i < bytes.size()) {
    const bool two = i + 1 < bytes.size();
    const auto n = (static_cast<unsigned char>(bytes[i]) << 16) |
                   (two ? static_cast<unsigned char>(bytes[i + 1]) << 8 : 0);
    out += kAlphabet[(n >> 18) & 63];
    out += kAlphabet[(n >> 12) & 63];
    out += two ? kAlphabet[(n >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

struct Errors {
  Eigen::VectorXd geod_deg, fingertip_mm;  // per frame: mean over joints / over fingertips
};

Errors frame_errors(const HandSkeleton& s, const HandLayout& layout, const Eigen::MatrixXd& a,
                    const Eigen::MatrixXd& truth) {
  const Eigen::MatrixXd geod = joint_geodesic_errors_deg(layout, a, truth);
  const Eigen::MatrixXd mm = joint_position_errors_mm(s, layout, a, truth);
  Errors e{geod.rowwise().mean(), Eigen::VectorXd::Zero(a.rows())};
  for (int f = 0; f < layout.n_fingers(); ++f) e.fingertip_mm += mm.col(kJointsPerFinger * f + 2);
  e.fingertip_mm /= layout.n_fingers();
  return e;
}

std::string errors_json(const Errors& e) {
  return "{\"geod_deg\":" + vector_json(e.geod_deg) + ",\"fingertip_mm\":" + vector_json(e.fingertip_mm) + "}";
}

}  // namespace

Eigen::MatrixXd predict_glove_stream(const Predictor& predictor, Eigen::MatrixXd& inputs, InputSanitizer& sanitizer,
                                     const PoseFilterOptions& filters, std::span<const double> times_s) {
  for (Eigen::Index r = 0; r < inputs.rows(); ++r) {
    RequestInputs x;
    for (int i = 0; i < 4; ++i) x[static_cast<std::size_t>(i)] = static_cast<float>(inputs(r, i));
    sanitizer.apply(x);
    for (int i = 0; i < 4; ++i) inputs(r, i) = x[static_cast<std::size_t>(i)];
  }
  if (filters.smooth || filters.mirror) return predictor.predict_batch(inputs, filters, times_s);
  return predictor.predict_batch(inputs);
}

void define_view(CLI::App& cmd, ViewArgs& a) {
  cmd.add_option("--model", a.model, "the model file")->required()->type_name("FILE");
  cmd.add_option("--data", a.data, "a recording (angles and glove inputs) to replay")->required()->type_name("rec.csv");
  cmd.add_option("--out", a.out, "the page's directory: new, empty, or written by view before")
      ->required()
      ->type_name("DIR");
  cmd.add_flag("--serve", a.serve, "after writing, serve DIR on 127.0.0.1 and print the URL (Ctrl-C stops)");
  cmd.add_option("--port", a.port, "with --serve: the port; 0 picks a free one")
      ->capture_default_str()
      ->transform(cli::in_range(0, 65535));
  cmd.add_option("--request-timeout", a.request_timeout_s,
                 "with --serve: close a connection whose request headers have not all arrived this long after "
                 "it opened or its last response")
      ->capture_default_str()
      ->type_name("S")
      ->transform(cli::in_range(0.1, 3600.0));
  cmd.add_flag("--allow-incomplete", a.allow_incomplete,
               "use a model whose training did not finish (a MODEL.partial checkpoint)");
}

int run_view(const ViewArgs& a, const std::function<Predictor(const std::string&)>& load) {
  check_out_dir(a);
  const fs::path assets = find_assets(a.argv0);
  // Each input read once (either may be a pipe): the model's bytes give the predictor and the
  // export's hash, the recording's bytes the recording and the glove inputs.
  const std::string model_bytes = read_model_file(a.model);
  const Predictor predictor = load(model_bytes);
  const std::string data_bytes = read_file(a.data, kCsvReadLimit);
  const Recording rec = parse_recording(a.data, data_bytes.data(), data_bytes.data() + data_bytes.size());
  if (!(rec.layout == predictor.layout())) {
    throw ConfigError("view: " + a.data + " has fingers " + rec.layout.letters() + " but the model predicts " +
                      predictor.layout().letters());
  }
  // Predicted exactly as `csv --in DATA` does: the file's 4 input columns, the server's policy.
  GloveInputs g = parse_glove_inputs(a.data, data_bytes.data(), data_bytes.data() + data_bytes.size());
  InputSanitizer sanitizer;
  const Eigen::MatrixXd predicted = predict_glove_stream(predictor, g.inputs, sanitizer);
  // The model file does not keep its training rows, so the SDK blend is fitted on this recording:
  // in the baseline's favour (it is scored on the rows it was fitted to).
  const Eigen::MatrixXd baseline = SdkBlendBaseline::fit(rec.layout, rec.inputs, rec.angles).predict(rec.inputs);
  const HandSkeleton skeleton = HandSkeleton::adult();
  const Errors pred_err = frame_errors(skeleton, rec.layout, predicted, rec.angles);
  const Errors base_err = frame_errors(skeleton, rec.layout, baseline, rec.angles);

  Eigen::VectorXd time(rec.rows());
  for (long i = 0; i < rec.rows(); ++i) {
    time(i) = rec.timestamps.empty() ? kDefaultFrameSeconds * static_cast<double>(i)
                                     : rec.timestamps[static_cast<std::size_t>(i)] - rec.timestamps.front();
  }
  nlohmann::json summary;
  for (const auto& [name, angles] : {std::pair{"predicted", &predicted}, std::pair{"baseline", &baseline}}) {
    const AngleMetrics am = angle_metrics(*angles, rec.angles);
    nlohmann::json j = {{"geod_deg", am.geod_deg}, {"mae_deg", am.mae_deg}};
    add_pose_metrics_json(pose_metrics(rec.layout, *angles, rec.angles, skeleton), rec.layout, j);
    summary[name] = j;
  }
  nlohmann::json meta = {{"model", fs::path(a.model).filename().string()},
                         {"model_summary", predictor.summary()},
                         {"data", fs::path(a.data).filename().string()},
                         {"layout", rec.layout.letters()},
                         {"columns", rec.layout.angle_columns()},
                         {"fingers", nlohmann::json::array()},
                         {"context", predictor.context()},
                         {"frames", rec.rows()},
                         {"timestamps_in_file", !rec.timestamps.empty()},
                         {"skeleton", skeleton.to_json()},
                         {"summary", summary},
                         {"onnx", {{"input", "glove"}, {"output", "angles"}}}};
  for (int f = 0; f < rec.layout.n_fingers(); ++f) meta["fingers"].push_back(rec.layout.finger_name(f));

  std::string data = "window.HR_DATA = {\"meta\":" + meta.dump() + ",\n\"time\":" + vector_json(time) +
                     ",\n\"inputs\":" + flat_json(rec.inputs) + ",\n\"recorded\":" + flat_json(rec.angles) +
                     ",\n\"predicted\":" + flat_json(predicted) + ",\n\"baseline\":" + flat_json(baseline) +
                     ",\n\"error\":{\"predicted\":" + errors_json(pred_err) + ",\"baseline\":" + errors_json(base_err) +
                     "}};\n";
  const OnnxExport onnx = export_onnx(predictor.model(), {fs::path(a.model).filename().string(),
                                                           sha256_hex(model_bytes), predictor.model().format_version});

  // Every file's bytes first, then the writes: a failure while reading the bundle writes nothing.
  PageFiles files;
  for (const char* f : kAssetFiles) {
    files[f] = std::make_shared<const std::string>(read_file((assets / f).string()));
  }
  files["data.js"] = std::make_shared<const std::string>(std::move(data));
  files["model.js"] = std::make_shared<const std::string>("window.HR_MODEL_BASE64 = \"" + base64(onnx.bytes) + "\";\n");
  const fs::path dir(a.out);
  fs::create_directories(dir);
  write_file_atomically((dir / kMarker).string(), kMarkerText);
  for (const auto& [name, bytes] : files) write_file_atomically((dir / name).string(), *bytes);
  std::printf("wrote %s/index.html: %ld frames of %s, %s; open it in a browser (file:// works)%s\n",
              a.out.c_str(), rec.rows(), a.data.c_str(), predictor.summary().c_str(),
              a.serve ? "" : ", or add --serve");
  for (const char* name : {"predicted", "baseline"}) {
    const nlohmann::json& j = summary[name];
    std::printf("  %-9s geodesic %.2f deg, fingertip %.2f mm, joints %.2f mm, implausible %.1f%% (recorded %.1f%%)\n",
                name, j.value("geod_deg", 0.0), j.value("fingertip_mm", 0.0), j.value("joint_mm", 0.0),
                100.0 * j.value("implausible_share_pred", 0.0), 100.0 * j.value("implausible_share_true", 0.0));
  }
  if (a.serve) {
    PageServerLimits limits;
    limits.request_timeout_s = a.request_timeout_s;
    serve_page(files, a.port, limits, [&](int port) {
      std::printf("serving %s on http://127.0.0.1:%d/index.html (loopback only; Ctrl-C stops)\n", a.out.c_str(), port);
      std::fflush(stdout);
    });
  }
  return 0;
}

}  // namespace handretarget::app
