// The apps run as a user runs them (support/child_process.h). Training killed at any moment
// leaves a model file that loads: the atomic write (POSIX fsync + rename, Windows
// FlushFileBuffers + MoveFileExW). Non-ASCII names, the system's own separators (backslashes
// on Windows) and CRLF files work from the command line through train, csv and info.
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>

#include "handretarget/core/atomic_file.h"
#include "handretarget/core/paths.h"
#include "handretarget/data/csv.h"
#include "handretarget/data/synthetic.h"
#include "handretarget/io/trained_model.h"
#include "support/child_process.h"

using namespace handretarget;
using namespace handretarget::test;

namespace {

struct Run {
  std::optional<int> code;  // nullopt: still running at the deadline (then killed)
  std::string out, err;
};

Run run_app(const std::string& bin, const std::vector<std::string>& args, double timeout_s = 120.0) {
  ChildProcess p(bin, args);
  const auto deadline = after_s(timeout_s);
  Run r;
  while (p.read_some(ChildProcess::Stream::kStdout, r.out, deadline) && TestClock::now() < deadline) {
  }
  while (p.read_some(ChildProcess::Stream::kStderr, r.err, deadline) && TestClock::now() < deadline) {
  }
  r.code = p.wait_exit(std::max(0.0, std::chrono::duration<double>(deadline - TestClock::now()).count()));
  return r;
}

// A fresh directory under the temp folder (removed first if a previous run left it).
std::filesystem::path fresh_dir(const std::filesystem::path& name) {
  const auto d = std::filesystem::temp_directory_path() / name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// A small FCNN config: epochs of a few milliseconds, so that saves come often.
void write_small_config(const std::string& path) {
  write_file_atomically(path, R"({"model": {"type": "fcnn", "hidden": [32, 16], "between": ["batchnorm", "dropout"]},
 "training": {"epochs": 3, "batch_size": 64, "seed": 1}})");
}

void write_synthetic(const std::string& path, int fingers, long rows, bool crlf) {
  SynthOptions so;
  so.fingers = fingers;
  so.rows = rows;
  so.seed = 5;
  write_recording(path, synthesize(so));
  if (!crlf) return;
  std::string text = read_file(path), out;
  for (char c : text) {
    if (c == '\n') out += '\r';
    out += c;
  }
  write_file_atomically(path, out);
}

int count(const std::string& text, const std::string& what) {
  int n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

}  // namespace

TEST_CASE("apps: training killed at any moment leaves a model file that loads", "[train][process]") {
  const auto dir = fresh_dir("handretarget-killed-training");
  const std::string data = utf8_name(dir / "glove.csv"), cfg = utf8_name(dir / "small.json"),
                    out = utf8_name(dir / "model.hrm");
  write_synthetic(data, 3, 1500, false);
  write_small_config(cfg);
  // A finished model first: what a kill must never destroy.
  const Run first = run_app(HANDRETARGET_TRAIN_BIN, {"--config", cfg, "--data", data, "--out", out, "--quiet"});
  INFO(first.out << first.err);
  REQUIRE(first.code == std::optional<int>(0));
  REQUIRE_NOTHROW(load_trained_model(out));
  // Killed after the k-th improved epoch (each one writes the model) plus a delay, so the kills
  // fall in training and in writes.
  for (const int delay_ms : {0, 2, 5, 11, 23}) {
    ChildProcess p(HANDRETARGET_TRAIN_BIN, {"--config", cfg, "--data", data, "--out", out, "--epochs", "100000"});
    std::string progress;
    const auto deadline = after_s(60.0);
    while (count(progress, " *  ") < 2 && TestClock::now() < deadline &&
           p.read_some(ChildProcess::Stream::kStdout, progress, deadline)) {
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    p.kill();
    INFO("killed " << delay_ms << " ms after the second improved epoch; it printed:\n" << progress);
    CHECK(count(progress, " *  ") >= 2);
    REQUIRE(p.wait_exit(10.0).has_value());
    CHECK_NOTHROW(load_trained_model(out));
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("apps: non-ASCII names, the system's separators and CRLF files work from the command line",
          "[train][process]") {
  // "Glove données 手袋" with a space, spelled as UTF-8 bytes; utf8_name() gives backslashes on Windows.
  const auto dir = fresh_dir(utf8_path("Glove donn\xc3\xa9""es \xe6\x89\x8b\xe8\xa2\x8b"));
  const std::string data = utf8_name(dir / utf8_path("s\xc3\xa9""ance 1.csv"));
  const std::string cfg = utf8_name(dir / "small.json");
  const std::string model = utf8_name(dir / utf8_path("mod\xc3\xa8le.hrm"));
  const std::string angles = utf8_name(dir / utf8_path("angles \xe2\x86\x92.csv"));
  write_synthetic(data, 5, 400, true);  // CRLF, as Unity on Windows writes them
  write_small_config(cfg);

  const Run train = run_app(HANDRETARGET_TRAIN_BIN, {"--config", cfg, "--data", data, "--out", model, "--quiet"});
  INFO(train.out << train.err);
  REQUIRE(train.code == std::optional<int>(0));
  CHECK_THAT(train.out, Catch::Contains("model written to " + model));
  const TrainedModel m = load_trained_model(model);
  CHECK(m.layout.n_angles() == 45);

  const Run csv = run_app(HANDRETARGET_PREDICT_BIN, {"csv", "--model", model, "--in", data, "--out", angles});
  INFO(csv.out << csv.err);
  REQUIRE(csv.code == std::optional<int>(0));
  CHECK_THAT(csv.out, Catch::Contains("predicted 400 rows") && Catch::Contains("wrote " + angles));
  CHECK(load_recording(angles).rows() == 400);

  const Run info = run_app(HANDRETARGET_PREDICT_BIN, {"info", "--model", model});
  REQUIRE(info.code == std::optional<int>(0));
  CHECK_THAT(info.out, Catch::Contains("model        " + model));

  // The error a user sees for a missing file names it as typed, with Linux's wording.
  const std::string absent = utf8_name(dir / utf8_path("absent \xc3\xa9.hrm"));
  const Run missing = run_app(HANDRETARGET_PREDICT_BIN, {"info", "--model", absent});
  CHECK(missing.code == std::optional<int>(1));
  CHECK_THAT(missing.err, Catch::StartsWith("handretarget-predict: error: " + absent + ": cannot open (No such file or directory)"));
  std::filesystem::remove_all(dir);
}
