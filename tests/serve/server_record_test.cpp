// serve --record and replay against a real server process: each connection's file has its inputs,
// times and replies; kill -9 loses at most the last second and never a file; an existing file
// is never overwritten; replay plays a log at its timestamps and --check agrees with csv.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "handretarget/core/file_io.h"
#include "handretarget/data/csv.h"
#include "handretarget/data/synthetic.h"
#include "handretarget/serve/hello.h"
#include "handretarget/serve/predictor.h"
#include "handretarget/serve/protocol.h"
#include "serve/serve_test_util.h"
#include "serve/server_process.h"
#include "support/scratch_dir.h"

using namespace handretarget;
using namespace handretarget::test;
namespace fs = std::filesystem;

namespace {

constexpr int kAngles = 27;

const std::string& model_file() { return small_fcnn_file(1); }

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  for (std::string c; std::getline(ss, c, ',');) {
    while (!c.empty() && c.front() == ' ') c.erase(c.begin());
    cells.push_back(c);
  }
  if (!line.empty() && line.back() == ',') cells.push_back("");
  return cells;
}

struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  bool ragged = false;
};

Table read_table(const std::string& path) {
  Table t;
  std::istringstream in(read_file(path));
  std::string line;
  std::getline(in, line);
  t.header = split(line);
  while (std::getline(in, line)) {
    t.rows.push_back(split(line));
    if (t.rows.back().size() != t.header.size()) t.ragged = true;
  }
  return t;
}

std::map<std::string, std::string> files_by_side(const fs::path& dir, const std::string& ext) {
  std::map<std::string, std::string> out;
  static const std::regex name_re(R"(\d{8}T\d{6}\.\d{3}Z-(left|right|unspecified)-\d+)");
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ext) continue;
    std::smatch m;
    const std::string stem = e.path().stem().string();
    if (std::regex_match(stem, m, name_re)) out[m[1]] = e.path().string();
  }
  return out;
}

// A v2 client sending timed frames; returns the reply's angles.
std::vector<float> v2_ask(TestClient& c, const RequestInputs& in, double t) {
  std::byte req[kTimedRequestBytes];
  encode_v2_request(in, true, t, req);
  REQUIRE(c.send_all(req, sizeof req));
  std::vector<std::byte> rep(v2_reply_bytes(kAngles));
  REQUIRE(c.recv_exact(rep.data(), rep.size(), 5.0));
  std::vector<float> out(kAngles);
  decode_reply(rep.data() + kReplyHeaderBytes, out);
  return out;
}

void read_server_hello(TestClient& c) {
  std::vector<std::byte> b(kServerHelloFixedBytes);
  REQUIRE(c.recv_exact(b.data(), b.size(), 5.0));
  const std::size_t n = server_hello_size(b);
  REQUIRE(n > 0);
  b.resize(n);
  REQUIRE(c.recv_exact(b.data() + kServerHelloFixedBytes, n - kServerHelloFixedBytes, 5.0));
  REQUIRE(decode_server_hello(b).accepted);
}

std::pair<int, std::string> run(const std::vector<std::string>& args) {
  ChildProcess p(HANDRETARGET_PREDICT_BIN, args);
  const auto deadline = after_s(60.0);
  std::string out, err;
  while (p.read_some(ChildProcess::Stream::kStdout, out, deadline) && TestClock::now() < deadline) {
  }
  while (p.read_some(ChildProcess::Stream::kStderr, err, deadline) && TestClock::now() < deadline) {
  }
  return {p.wait_exit(5.0).value_or(-1), out + err};
}

}  // namespace

#ifndef _WIN32
TEST_CASE("serve --record: a file per connection with inputs, times and replies, kill -9 loses at most the last second",
          "[serve][server][record]") {
  ScratchDir dir("record");
  const std::string rec_dir = dir / "sessions";
  ServerProcess s({"serve", "--model", model_file(), "--port", "0", "--record", rec_dir});
  REQUIRE(s.wait_ready() > 0);
  TestClient v1(s.port());
  TestClient v2(s.port());
  HelloOptions o;
  o.side = GloveSide::kLeft;
  o.mirror = true;
  o.timestamps = true;
  const auto h = encode_hello(o);
  REQUIRE(v2.send_all(h.data(), h.size()));
  read_server_hello(v2);
  // Both connections send until the kill; every reply is kept with the time it arrived.
  std::vector<std::vector<float>> v1_replies, v2_replies;
  std::vector<RequestInputs> sent;
  std::vector<TestClock::time_point> answered;
  const auto stop_at = after_s(2.0);
  for (int i = 0; TestClock::now() < stop_at; ++i) {
    const RequestInputs in{0.001f * static_cast<float>(i % 1000), 0.5f, i % 7 == 0 ? 1.5f : 0.25f, 0.75f};
    sent.push_back(in);
    std::byte req[kRequestBytes];
    encode_request(in, req);
    REQUIRE(v1.send_all(req, sizeof req));
    std::vector<std::byte> rep(reply_bytes(kAngles));
    REQUIRE(v1.recv_exact(rep.data(), rep.size(), 5.0));
    std::vector<float> a(kAngles);
    decode_reply(rep.data(), a);
    v1_replies.push_back(a);
    v2_replies.push_back(v2_ask(v2, in, 0.05 * i));
    answered.push_back(TestClock::now());
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const auto killed = TestClock::now();
  s.process().kill();
  REQUIRE(s.wait_exit(10.0).has_value());

  const auto csvs = files_by_side(rec_dir, ".csv");
  const auto jsons = files_by_side(rec_dir, ".json");
  REQUIRE(csvs.size() == 2);  // never a file lost: both were created with their header
  REQUIRE(jsons.size() == 2);
  REQUIRE(csvs.count("unspecified") == 1);
  REQUIRE(csvs.count("left") == 1);
  const nlohmann::json meta = nlohmann::json::parse(read_file(jsons.at("left")));
  CHECK(meta["protocol"] == 2);
  CHECK(meta["side"] == "left");
  CHECK(meta["mirror"] == true);
  CHECK(meta["timestamps"] == true);
  CHECK(meta["smooth"] == false);
  CHECK(nlohmann::json::parse(read_file(jsons.at("unspecified")))["protocol"] == 1);

  // Every request answered more than a second before the kill is in the file.
  std::size_t due = 0;
  while (due < answered.size() && killed - answered[due] > std::chrono::seconds(1)) ++due;
  INFO(sent.size() << " requests sent, " << due << " answered over a second before the kill");
  REQUIRE(due > 10);
  for (const auto& [side, path] : csvs) {
    INFO(path);
    const Table t = read_table(path);
    CHECK(!t.ragged);  // whole rows only
    REQUIRE(t.header.size() == 1 + kAngles + 4 + 2);
    CHECK(t.header[0] == "TimeStamp");
    CHECK(t.header[1] == "Joint1Tx");
    CHECK(t.header[1 + kAngles] == "ThumbClosure");
    CHECK(t.header[t.header.size() - 2] == "SenderTime");
    CHECK(t.header.back() == "Status");
    CHECK(t.rows.size() >= due);
    CHECK(t.rows.size() <= sent.size());
    const auto& replies = side == "left" ? v2_replies : v1_replies;
    double prev_t = -1;
    for (std::size_t r = 0; r < std::min(t.rows.size(), sent.size()); ++r) {
      const auto& row = t.rows[r];
      const double ts = std::stod(row[0]);
      CHECK(ts >= prev_t);
      prev_t = ts;
      for (int a = 0; a < kAngles; ++a) {
        if (std::stof(row[static_cast<std::size_t>(1 + a)]) != replies[r][static_cast<std::size_t>(a)]) {
          FAIL("row " << r << " angle " << a << ": " << row[static_cast<std::size_t>(1 + a)] << " vs reply "
                      << replies[r][static_cast<std::size_t>(a)]);
        }
      }
      // The inputs as received, before the input policy (1.5 stays 1.5).
      for (int k = 0; k < 4; ++k) CHECK(std::stof(row[static_cast<std::size_t>(1 + kAngles + k)]) == sent[r][static_cast<std::size_t>(k)]);
      if (side == "left") {
        CHECK(std::stod(row[row.size() - 2]) == 0.05 * static_cast<double>(r));
        CHECK(row.back() == (r % 7 == 0 ? "1" : "0"));  // clamped
      } else {
        CHECK(row[row.size() - 2].empty());
        CHECK(row.back().empty());
      }
    }
  }

  // A second server recording into the same directory never touches the first one's files.
  std::map<std::string, std::string> before;
  for (const auto& e : fs::directory_iterator(rec_dir)) before[e.path().string()] = read_file(e.path().string());
  ServerProcess s2({"serve", "--model", model_file(), "--port", "0", "--record", rec_dir});
  REQUIRE(s2.wait_ready() > 0);
  {
    TestClient c(s2.port());
    std::byte req[kRequestBytes];
    encode_request({0.1f, 0.2f, 0.3f, 0.4f}, req);
    REQUIRE(c.send_all(req, sizeof req));
    std::vector<std::byte> rep(reply_bytes(kAngles));
    REQUIRE(c.recv_exact(rep.data(), rep.size(), 5.0));
  }
  s2.stop();
  REQUIRE(s2.wait_exit(10.0) == 0);
  CHECK_THAT(s2.read_stdout(), Catch::Contains("recorded 1 (0 recording errors)"));
  int files = 0;
  for (const auto& e : fs::directory_iterator(rec_dir)) {
    ++files;
    const auto it = before.find(e.path().string());
    if (it != before.end()) CHECK(read_file(e.path().string()) == it->second);
  }
  CHECK(files == 6);
}
#endif

TEST_CASE("serve --record refuses a directory it cannot write", "[serve][server][record]") {
  ScratchDir dir("record-bad");
  const std::string file = dir / "a-file";
  write_file_atomically(file, "x");
  const auto [status, out] = run({"serve", "--model", model_file(), "--port", "0", "--record", file});
  CHECK(status != 0);
  CHECK_THAT(out, Catch::Contains("--record") && Catch::Contains(file));
}

TEST_CASE("replay: plays a log at its timestamps to a server, --check agrees with csv", "[serve][server][replay]") {
  ScratchDir dir("replay");
  SynthOptions so;
  so.fingers = 3;
  so.rows = 40;
  so.seed = 9;
  const std::string log = dir / "glove.csv";
  write_recording(log, synthesize(so));
  ServerProcess s({"serve", "--model", model_file(), "--port", "0"});
  REQUIRE(s.wait_ready() > 0);
  const std::string port = std::to_string(s.port());
  // 40 rows at 20 Hz = 1.95 s of log; at --speed 4 about half a second.
  const auto t0 = TestClock::now();
  const auto [status, out] = run({"replay", "--in", log, "--port", port, "--speed", "4", "--side", "left", "--smooth",
                                  "4,3", "--mirror", "--out", dir / "replies.csv", "--check", "--model", model_file()});
  const double took = std::chrono::duration<double>(TestClock::now() - t0).count();
  INFO(out);
  CHECK(status == 0);
  CHECK_THAT(out, Catch::Contains("replayed 40 rows"));
  CHECK_THAT(out, Catch::Matches("[\\s\\S]*latency_us p50 [0-9.]+ p99 [0-9.]+ max [0-9.]+[\\s\\S]*"));
  CHECK_THAT(out, Catch::Contains("check: every reply equals csv"));
  CHECK(took > 1.95 / 4 * 0.9);
  // The replies file is csv's output for the same options.
  const auto [st2, out2] = run({"csv", "--model", model_file(), "--in", log, "--out", dir / "csv.csv", "--smooth", "4,3", "--mirror"});
  REQUIRE(st2 == 0);
  const Recording a = load_recording(dir / "replies.csv");
  const Recording b = load_recording(dir / "csv.csv");
  REQUIRE(a.rows() == 40);
  CHECK((a.angles - b.angles).cwiseAbs().maxCoeff() < 1e-4);
  CHECK(a.timestamps == b.timestamps);
  // Never over the log itself (as csv); a wrong model is caught by --check.
  const auto [st3, out3] = run({"replay", "--in", log, "--port", port, "--out", log});
  INFO(out3);
  CHECK(st3 == 1);
  CHECK_THAT(out3, Catch::Contains("--out") && Catch::Contains("--in"));
  CHECK(load_recording(log).rows() == 40);
  const auto [st4, out4] = run({"replay", "--in", log, "--port", port, "--out", dir / "r4.csv", "--check", "--model",
                                small_fcnn_file(2)});
  INFO(out4);
  CHECK(st4 == 1);
  CHECK_THAT(out4, Catch::Contains("check: FAILED"));
  // Without a TimeStamp column the rows are 0.05 s apart (the logger's 20 Hz): 10 rows take 0.45 s.
  const std::string bare = dir / "bare.csv";
  {
    std::string text = "ThumbClosure,IndexClosure,MiddleClosure,ThumbAbduction\n";
    for (int r = 0; r < 10; ++r) text += std::to_string(0.1 * r) + ",0.5,0.25,0.75\n";
    write_file_atomically(bare, text);
  }
  const auto t1 = TestClock::now();
  const auto [st6, out6] = run({"replay", "--in", bare, "--port", port, "--smooth", "1,0", "--out", dir / "bare-replies.csv",
                                "--check", "--model", model_file()});
  const double took_bare = std::chrono::duration<double>(TestClock::now() - t1).count();
  INFO(out6);
  CHECK(st6 == 0);
  CHECK_THAT(out6, Catch::Contains("replayed 10 rows") && Catch::Contains("check: every reply equals csv"));
  CHECK(took_bare > 0.45 * 0.9);
  // A server that speaks only v1 is named as such: here, nothing listens, so the connect fails.
  const auto [st5, out5] = run({"replay", "--in", log, "--port", "1", "--out", dir / "r5.csv"});
  CHECK(st5 != 0);
  CHECK_THAT(out5, Catch::Contains("cannot connect"));
}
