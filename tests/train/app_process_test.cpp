// The apps run as a user runs them (support/child_process.h). Training killed while it writes
// its checkpoint leaves the previous model as it was and a checkpoint that loads: the atomic
// write (core/file_io.h: POSIX fsync + rename, Windows FlushFileBuffers + MoveFileExW). Non-ASCII names, the system's own separators (backslashes
// on Windows) and CRLF files work from the command line through train, csv and info.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>

#include "handretarget/core/file_io.h"
#include "handretarget/core/paths.h"
#include "handretarget/data/csv.h"
#include "handretarget/data/synthetic.h"
#include "handretarget/io/model_checkpoint.h"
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

// A small FCNN config: quick to train.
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

// Name -> (size, modification time) of every entry: a change means a write has begun.
std::map<std::string, std::pair<std::uintmax_t, std::filesystem::file_time_type>> snapshot(const std::filesystem::path& dir) {
  std::map<std::string, std::pair<std::uintmax_t, std::filesystem::file_time_type>> s;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    std::error_code ignored;  // an entry may vanish (a rename) while we look
    s[utf8_name(e.path().filename())] = {e.file_size(ignored), e.last_write_time(ignored)};
  }
  return s;
}

}  // namespace

TEST_CASE("apps: training killed while it writes its checkpoint keeps the previous model, and the checkpoint loads", "[train][process]") {
  const auto dir = fresh_dir("handretarget-killed-training");
  const std::string data = utf8_name(dir / "glove.csv"), out = utf8_name(dir / "model.hrm");
  const std::string cfg = HANDRETARGET_SOURCE_DIR "/configs/fcnn.json";  // the published FCNN: a 0.7 MB file
  write_synthetic(data, 3, 1500, false);
  // A finished model first: what a kill must never destroy.
  const Run first = run_app(HANDRETARGET_TRAIN_BIN, {"--config", cfg, "--data", data, "--out", out, "--epochs", "2", "--quiet"});
  INFO(first.out << first.err);
  REQUIRE(first.code == std::optional<int>(0));
  REQUIRE_NOTHROW(load_trained_model(out));
  const std::string finished = read_file(out);
  // Training writes its best epoch so far to MODEL.partial at every improvement, and MODEL only
  // when it finishes (io/model_checkpoint.h). The kill comes as soon as anything in the folder
  // changes (a temporary file appears, or the checkpoint is touched), plus a delay, so it falls
  // inside the writes: a write in place would leave a torn checkpoint.
  for (const int delay_ms : {0, 0, 1, 3, 10}) {
    const auto before = snapshot(dir);
    ChildProcess p(HANDRETARGET_TRAIN_BIN, {"--config", cfg, "--data", data, "--out", out, "--epochs", "100000", "--quiet"});
    const auto deadline = after_s(60.0);
    while (snapshot(dir) == before && TestClock::now() < deadline) {
    }
    REQUIRE(TestClock::now() < deadline);
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    p.kill();
    REQUIRE(p.wait_exit(10.0).has_value());
    INFO("killed " << delay_ms << " ms after the folder changed");
    CHECK(read_file(out) == finished);  // the previous finished model, untouched
    const std::string partial = out + ".partial";
    if (std::filesystem::exists(utf8_path(partial))) {
      bool complete = true;
      REQUIRE_NOTHROW(complete = is_complete_model(load_trained_model(partial)));
      CHECK_FALSE(complete);
    }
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
