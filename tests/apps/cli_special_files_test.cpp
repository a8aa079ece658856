// The apps as programs, given files that are not regular files: every output of every command
// that exists as a FIFO, a device node or a socket is refused by option and path and left as it
// is; /dev/zero, endless pipes and a 1 GB line as input fail fast naming the file and the limit;
// a recording or model given as a pipe is hashed as read, once.
#include <catch2/catch.hpp>

#include <chrono>
#include <cstring>
#include <memory>
#include <filesystem>
#include <fstream>

#include "apps/run_app.h"
#include "handretarget/core/file_io.h"
#include "handretarget/data/csv.h"
#include "handretarget/data/synthetic.h"
#include "handretarget/io/sha256.h"
#include "handretarget/io/trained_model.h"
#include "serve/serve_test_util.h"
#include "support/scratch_dir.h"
#include "support/special_files.h"

using namespace handretarget;
using namespace handretarget::test;
namespace fs = std::filesystem;

namespace {

std::string bytes_of(const std::string& path) { return read_file(path); }

struct Files : ScratchDir {
  std::string csv, model;
  explicit Files(const std::string& name) : ScratchDir("special-" + name), csv(*this / "x.csv"), model(*this / "m.hrm") {
    write_recording(csv, synthesize({.fingers = 3, .rows = 300, .seed = 5}));
    fs::copy_file(small_fcnn_file(1), model);
  }
};

// The special files an output can be, made at path: what each is called in messages, and its
// kind_of. The device node needs CAP_MKNOD; without it the case is left out (and said so).
struct Special {
  std::string kind;     // kind_of()
  std::string message;  // "is a FIFO"
};
std::vector<Special> make_special(const std::string& path, int which) {
  switch (which) {
    case 0:
      make_fifo(path);
      return {{"fifo", "is a FIFO, not a regular file; refusing to replace it"}};
    case 1:
      if (!make_null_device(path)) {
        WARN("SKIPPED: device node case: mknod is not permitted here");
        return {};
      }
      return {{"char", "is a character device, not a regular file; refusing to replace it"}};
    default:
      make_socket_file(path);
      return {{"socket", "is a socket, not a regular file; refusing to replace it"}};
  }
}

// A stand-in for the page's bundle (the build makes the real one only where node is installed):
// view needs its files, not their contents, to write and serve the page.
void use_stand_in_viewer_assets(const ScratchDir& d) {
  const fs::path dir = d.path() / "assets";
  fs::create_directories(dir);
  for (const char* f : {"index.html", "viewer.js", "ort-wasm.js"}) std::ofstream(dir / f) << "// " << f << "\n";
  ::setenv("HANDRETARGET_VIEWER_ASSETS", dir.c_str(), 1);
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

TEST_CASE("every output of every command that is a FIFO, device node or socket is refused and left alone",
          "[apps][files][special]") {
  Files d("outputs");
  fs::create_directories(d.path() / "configs");
  std::ofstream(d / "configs/fcnn-a.json") << R"({"training": {"epochs": 1}})";
  std::ofstream(d / "table.csv") << "x,y\n0,1\n1,2\n";
  // Each case: the program, its arguments with "@" for the special output, the option named,
  // and, for outputs inside a directory, that directory (made first).
  struct Case {
    const std::string* bin;
    std::vector<std::string> args;
    std::string option;
    std::string in_dir;  // the special file's directory, if the option names a directory
    std::string name;    // the special file's name in it
  };
  const std::string& t = train_bin();
  const std::string& p = predict_bin();
  const std::vector<Case> cases = {
      {&t, {"--epochs", "1", "--data", d.csv, "--out", "@"}, "--out", "", ""},
      {&t, {"--epochs", "1", "--data", d.csv, "--out", d / "n.hrm", "--metrics", "@"}, "--metrics", "", ""},
      {&t, {"--epochs", "1", "--data", d.csv, "--out", d / "n.hrm", "--plots", d / "plots"}, "--plots", d / "plots",
       "loss_curve.svg"},
      {&t, {"eval", "--model", d.model, "--data", d.csv, "--metrics", "@"}, "--metrics", "", ""},
      {&t, {"eval", "--model", d.model, "--data", d.csv, "--plots", d / "eplots"}, "--plots", d / "eplots",
       "mae_per_joint.svg"},
      {&t, {"finetune", "--model", d.model, "--data", d.csv, "--epochs", "1", "--out", "@"}, "--out", "", ""},
      {&t, {"finetune", "--model", d.model, "--data", d.csv, "--epochs", "1", "--out", d / "f.hrm", "--metrics", "@"},
       "--metrics", "", ""},
      {&t, {"synth", "--fingers", "3", "--rows", "10", "--out", "@"}, "--out", "", ""},
      {&t, {"plot", "--table", d / "table.csv", "--out", "@"}, "--out", "", ""},
      {&t, {"suite", "--configs", d / "configs", "--data", d.csv, "--out", d / "runs"}, "--out", d / "runs/fcnn-a",
       "model.hrm"},
      {&p, {"csv", "--model", d.model, "--in", d.csv, "--out", "@"}, "--out", "", ""},
      {&p, {"export", "--model", d.model, "--out", "@"}, "--out", "", ""},
      {&p, {"upgrade", "--model", d.model, "--out", "@"}, "--out", "", ""},
      {&p, {"view", "--model", d.model, "--data", d.csv, "--out", d / "page"}, "--out", d / "page", "data.js"},
  };
  int n = 0;
  for (const Case& c : cases) {
    for (int which = 0; which < 3; ++which) {
      std::string target;
      if (c.in_dir.empty()) {
        target = d / ("out" + std::to_string(n++));
      } else {
        fs::remove_all(c.in_dir);
        fs::create_directories(c.in_dir);
        target = c.in_dir + "/" + c.name;
      }
      const std::vector<Special> made = make_special(target, which);
      if (made.empty()) continue;
      std::vector<std::string> args = c.args;
      for (auto& a : args) {
        if (a == "@") a = target;
      }
      const AppResult r = run_app(*c.bin, args, 60.0);
      INFO(args.front() << " " << c.option << " " << target << "\nstdout: " << r.out << "\nstderr: " << r.err);
      CHECK(r.code == 1);
      CHECK_THAT(r.err, Catch::Contains("error: " + c.option + " " + target + ": " + made[0].message));
      CHECK_THAT(r.out, !Catch::Contains("epoch") && !Catch::Contains("wrote"));
      CHECK(kind_of(target) == made[0].kind);
    }
  }
}

TEST_CASE("view checks every page file before writing any: a directory named data.js replaces nothing",
          "[apps][files][special]") {
  Files d("view-dir");
  const fs::path page = d.path() / "page";
  fs::create_directories(page / "data.js");
  std::ofstream(page / ".handretarget-view") << "written by handretarget-predict view\n";
  std::ofstream(page / "index.html") << "old page";
  std::ofstream(page / "viewer.js") << "old script";
  const AppResult r = run_app(predict_bin(), {"view", "--model", d.model, "--data", d.csv, "--out", page.string()});
  INFO(r.err);
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Catch::Contains("error: --out " + (page / "data.js").string() + ": is a directory"));
  CHECK(bytes_of((page / "index.html").string()) == "old page");
  CHECK(bytes_of((page / "viewer.js").string()) == "old script");
  CHECK_FALSE(fs::exists(page / "model.js"));
  CHECK(fs::is_directory(page / "data.js"));
}

TEST_CASE("/dev/zero as a model, config, recording or glove input fails fast, naming the file and the limit",
          "[apps][files][special]") {
  Files d("zero");
  use_stand_in_viewer_assets(d);
  const std::string zero = "/dev/zero";
  const std::string magic = "error: /dev/zero: bytes 0-7: wrong magic";
  const std::string line = "error: /dev/zero: line 1 is longer than 64 KiB (65536 bytes), the limit for a line of a CSV file";
  const std::string config = "error: /dev/zero: more than 1 MiB (1048576 bytes), the limit for a config file";
  struct Case {
    const std::string* bin;
    std::vector<std::string> args;
    std::string message;
  };
  const std::string& t = train_bin();
  const std::string& p = predict_bin();
  const std::vector<Case> cases = {
      {&t, {"--config", zero, "--data", d.csv, "--out", d / "n.hrm"}, config},
      {&t, {"--epochs", "1", "--data", zero, "--out", d / "n.hrm"}, line},
      {&t, {"--epochs", "1", "--data", d.csv, "--test-data", zero, "--out", d / "n.hrm"}, line},
      {&t, {"eval", "--model", zero, "--data", d.csv}, magic},
      {&t, {"eval", "--model", d.model, "--data", zero}, line},
      {&t, {"finetune", "--model", zero, "--data", d.csv, "--out", d / "f.hrm"}, magic},
      {&t, {"finetune", "--model", d.model, "--data", zero, "--out", d / "f.hrm"}, line},
      {&t, {"plot", "--table", zero, "--out", d / "p.svg"}, line},
      {&p, {"csv", "--model", zero, "--in", d.csv, "--out", d / "p.csv"}, magic},
      {&p, {"csv", "--model", d.model, "--in", zero, "--out", d / "p.csv"}, line},
      {&p, {"info", "--model", zero}, magic},
      {&p, {"export", "--model", zero, "--out", d / "m.onnx"}, magic},
      {&p, {"serve", "--model", zero, "--port", "0"}, magic},
      {&p, {"view", "--model", zero, "--data", d.csv, "--out", d / "page"}, magic},
      {&p, {"view", "--model", d.model, "--data", zero, "--out", d / "page2"}, line},
  };
  for (const Case& c : cases) {
    const auto t0 = std::chrono::steady_clock::now();
    const AppResult r = run_app(*c.bin, c.args, 30.0);
    const double s = seconds_since(t0);
    INFO(c.args.front() << " " << c.args[1] << "\nstdout: " << r.out << "\nstderr: " << r.err);
    CHECK(r.code == 1);
    CHECK_THAT(r.err, Catch::Contains(c.message));
    CHECK_THAT(r.err, !Catch::Contains("bad_alloc"));
    CHECK(s < 5.0);
  }
}

TEST_CASE("a 1 GB CSV line, from a file or an endless pipe, is refused after its first 64 KiB", "[apps][files][special]") {
  Files d("long-line");
  // A sparse file: a header line, then 1 GB of zero bytes with no line break (no disk space used).
  const std::string sparse = d / "long.csv";
  {
    std::ofstream(sparse) << "ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n";
    fs::resize_file(sparse, 1ull << 30);
  }
  auto t0 = std::chrono::steady_clock::now();
  AppResult r = run_app(predict_bin(), {"csv", "--model", d.model, "--in", sparse, "--out", d / "p.csv"}, 30.0);
  INFO(r.err);
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Catch::Contains("error: " + sparse + ": line 2 is longer than 64 KiB (65536 bytes)"));
  CHECK(seconds_since(t0) < 2.0);

  // A pipe that would deliver a 1 GB line: the reader stops and closes it; the writer sees EPIPE
  // long before the gigabyte.
  const std::string fifo = d / "line.fifo";
  make_fifo(fifo);
  std::uint64_t offered = 0;
  FifoWriter w(fifo, [&offered]() {
    if (offered >= (1ull << 30)) return std::string();
    offered += 1 << 16;
    return offered == (1 << 16) ? std::string("Joint1Tx,") + std::string((1 << 16) - 9, '1') : std::string(1 << 16, '1');
  });
  t0 = std::chrono::steady_clock::now();
  r = run_app(train_bin(), {"--epochs", "1", "--data", fifo, "--out", d / "n.hrm"}, 30.0);
  w.join();
  INFO(r.err);
  CHECK(r.code == 1);
  CHECK_THAT(r.err, Catch::Contains("error: " + fifo + ": line 1 is longer than 64 KiB (65536 bytes)"));
  CHECK(seconds_since(t0) < 2.0);
  CHECK(w.reader_closed());
  CHECK(w.written() < (16u << 20));
}

TEST_CASE("a recording and a base model given as pipes are hashed as read, once", "[apps][files][special]") {
  Files d("pipes");
  const std::string csv_bytes = bytes_of(d.csv);
  const std::string fifo = d / "data.fifo";
  make_fifo(fifo);
  {
    FifoWriter w(fifo, FifoWriter::once(csv_bytes));
    const AppResult r = run_app(train_bin(), {"--epochs", "1", "--data", fifo, "--out", d / "t.hrm"}, 60.0);
    w.join();
    INFO(r.err);
    REQUIRE(r.code == 0);
  }
  const TrainedModel t = load_trained_model(d / "t.hrm");
  REQUIRE(t.training["train_files"].size() == 1);
  CHECK(t.training["train_files"][0]["path"] == fifo);
  CHECK(t.training["train_files"][0]["bytes"] == csv_bytes.size());
  CHECK(t.training["train_files"][0]["sha256"] == sha256_hex(csv_bytes));
  CHECK(sha256_hex(csv_bytes) != sha256_hex(""));

  // finetune: the base model and the data both through pipes.
  const std::string model_bytes = bytes_of(d.model);
  const std::string model_fifo = d / "model.fifo";
  make_fifo(model_fifo);
  {
    FifoWriter wm(model_fifo, FifoWriter::once(model_bytes));
    FifoWriter wd(fifo, FifoWriter::once(csv_bytes));
    const AppResult r = run_app(
        train_bin(), {"finetune", "--model", model_fifo, "--data", fifo, "--epochs", "1", "--out", d / "f.hrm"}, 60.0);
    wm.join();
    wd.join();
    INFO(r.err);
    REQUIRE(r.code == 0);
  }
  const TrainedModel f = load_trained_model(d / "f.hrm");
  const nlohmann::json& lineage = f.training["finetune"];
  INFO(f.training.dump(1));
  CHECK(lineage["base_model"]["sha256"] == sha256_hex(model_bytes));
  CHECK(lineage["base_model"]["bytes"] == model_bytes.size());
  CHECK(lineage["data_files"][0]["sha256"] == sha256_hex(csv_bytes));
  CHECK(lineage["data_files"][0]["bytes"] == csv_bytes.size());

  // view: the model and the recording through pipes give the page the files give.
  use_stand_in_viewer_assets(d);
  for (const bool piped : {false, true}) {
    std::unique_ptr<FifoWriter> wm, wd;
    if (piped) {
      wm = std::make_unique<FifoWriter>(model_fifo, FifoWriter::once(model_bytes));
      wd = std::make_unique<FifoWriter>(fifo, FifoWriter::once(csv_bytes));
    }
    const std::string page = d / (piped ? "piped" : "files");
    const AppResult r = run_app(predict_bin(), {"view", "--model", piped ? model_fifo : d.model, "--data",
                                                piped ? fifo : d.csv, "--out", page},
                                60.0);
    if (wm) wm->join();
    if (wd) wd->join();
    INFO(r.err);
    REQUIRE(r.code == 0);
  }
  // The pages differ only in the names recorded (the model's, the recording's file name).
  const auto without_names = [](std::string s) {
    for (const char* name : {"model.fifo", "m.hrm", "data.fifo", "x.csv"}) {
      for (std::size_t at; (at = s.find(name)) != std::string::npos;) s.erase(at, std::strlen(name));
    }
    return s;
  };
  CHECK(without_names(bytes_of(d / "piped/data.js")) == without_names(bytes_of(d / "files/data.js")));
  CHECK(without_names(bytes_of(d / "piped/model.js")).size() > 1000);
}
