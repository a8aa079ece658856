// Protocol v2 against a real handretarget-predict serve process on loopback: per-connection
// options (a left and a right glove on one server, each equal to `csv` with its options), the
// status byte, bad hellos (an error naming the field, then close, everyone else still served),
// and many v1 and v2 connections at once.
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <latch>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>

#include "handretarget/core/file_io.h"
#include "handretarget/data/csv.h"
#include "handretarget/data/synthetic.h"
#include "handretarget/serve/glove_inputs.h"
#include "handretarget/serve/hello.h"
#include "handretarget/serve/predictor.h"
#include "handretarget/serve/protocol.h"
#include "serve/serve_test_util.h"
#include "serve/server_process.h"
#include "support/scratch_dir.h"

using namespace handretarget;
using namespace handretarget::test;

namespace {

constexpr int kAngles = 27;  // the 3-finger test model

const std::string& model_file() { return small_fcnn_file(1); }

const Predictor& reference() {
  static const Predictor p = Predictor::from_file(model_file());
  return p;
}

// Runs a program to its end (60 s at most): exit status and stdout + stderr.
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

// A v2 client: sends the hello, reads the server's hello reply.
struct V2Client {
  TestClient c;
  HelloOptions options;
  ServerHello hello;
  V2Client(int port, const HelloOptions& o) : c(port), options(o) {
    const auto h = encode_hello(o);
    REQUIRE(c.send_all(h.data(), h.size()));
    hello = read_message(c);
  }
  static ServerHello read_message(TestClient& c) {
    std::vector<std::byte> b(kServerHelloFixedBytes);
    REQUIRE(c.recv_exact(b.data(), b.size(), 5.0));
    const std::size_t n = server_hello_size(b);
    REQUIRE(n >= kServerHelloFixedBytes);
    b.resize(n);
    REQUIRE(c.recv_exact(b.data() + kServerHelloFixedBytes, n - kServerHelloFixedBytes, 5.0));
    return decode_server_hello(b);
  }
  // One request -> status and angles.
  std::uint8_t ask(const RequestInputs& in, double t, std::vector<float>& angles) {
    std::byte req[kTimedRequestBytes];
    encode_v2_request(in, options.timestamps, t, req);
    REQUIRE(c.send_all(req, options.request_bytes()));
    std::vector<std::byte> rep(v2_reply_bytes(kAngles));
    REQUIRE(c.recv_exact(rep.data(), rep.size(), 5.0));
    angles.resize(kAngles);
    decode_reply(rep.data() + kReplyHeaderBytes, angles);
    CHECK(rep[1] == std::byte{0});
    CHECK(rep[2] == std::byte{0});
    CHECK(rep[3] == std::byte{0});
    return std::to_integer<std::uint8_t>(rep[0]);
  }
};

std::vector<float> v1_ask(TestClient& c, const RequestInputs& in) {
  std::byte req[kRequestBytes];
  encode_request(in, req);
  REQUIRE(c.send_all(req, sizeof req));
  std::vector<std::byte> rep(reply_bytes(kAngles));
  REQUIRE(c.recv_exact(rep.data(), rep.size(), 5.0));
  std::vector<float> out(kAngles);
  decode_reply(rep.data(), out);
  return out;
}

double angle_diff(double a, double b) {
  const double d = std::fmod(std::abs(a - b), 360.0);
  return std::min(d, 360.0 - d);
}

// A glove log in the Unity logger's format (TimeStamp, angles, inputs): synthetic, 20 Hz.
std::string write_log(const ScratchDir& dir, const std::string& name, std::uint64_t seed, long rows) {
  SynthOptions so;
  so.fingers = 3;
  so.rows = rows;
  so.seed = seed;
  const std::string path = dir / name;
  write_recording(path, synthesize(so));
  return path;
}

HelloOptions left_glove() {
  HelloOptions o;
  o.side = GloveSide::kLeft;
  o.mirror = true;
  o.smooth = true;
  o.min_cutoff_hz = 4.0;
  o.beta = 3.0;
  o.timestamps = true;
  return o;
}

HelloOptions right_glove() {
  HelloOptions o;
  o.side = GloveSide::kRight;
  return o;
}

}  // namespace

TEST_CASE("v2: a left and a right glove on one server at once, each equal to csv with its options", "[serve][server][v2]") {
  ScratchDir dir("v2-two-gloves");
  const std::string left_log = write_log(dir, "left.csv", 21, 300);
  const std::string right_log = write_log(dir, "right.csv", 22, 300);
  // csv on each log with the options its glove's hello asks for.
  const auto [st1, out1] = run({"csv", "--model", model_file(), "--in", left_log, "--out", dir / "left-angles.csv",
                                "--smooth", "4,3", "--mirror"});
  INFO(out1);
  REQUIRE(st1 == 0);
  const auto [st2, out2] = run({"csv", "--model", model_file(), "--in", right_log, "--out", dir / "right-angles.csv"});
  INFO(out2);
  REQUIRE(st2 == 0);
  const Recording left_want = load_recording(dir / "left-angles.csv");
  const Recording right_want = load_recording(dir / "right-angles.csv");
  const GloveInputs left_in = read_glove_inputs(left_log);
  const GloveInputs right_in = read_glove_inputs(right_log);
  REQUIRE(left_in.timestamps.size() == static_cast<std::size_t>(left_in.rows()));

  // The server's own --smooth/--mirror are for connections without a hello: set them to
  // something neither glove asks for, to show each hello's options replace them.
  ServerProcess s({"serve", "--model", model_file(), "--port", "0", "--smooth", "0.5,0"});
  REQUIRE(s.wait_ready() > 0);
  V2Client left(s.port(), left_glove());
  V2Client right(s.port(), right_glove());
  for (const V2Client* g : {&left, &right}) {
    CHECK(g->hello.accepted);
    CHECK(g->hello.n_angles == kAngles);
    CHECK(g->hello.status == kStatusOk);
    CHECK(g->hello.options.flags() == g->options.flags());
    CHECK(g->hello.options.side == g->options.side);
    CHECK_THAT(g->hello.text, Catch::Contains("fcnn") && Catch::Contains("27 angles"));
  }
  CHECK(left.hello.options.min_cutoff_hz == 4.0);
  CHECK(left.hello.options.beta == 3.0);

  // Both at once, from two threads; each reply checked against its own csv row.
  double worst[2] = {0, 0};
  int bad_status[2] = {0, 0};
  auto play = [&](V2Client& g, const GloveInputs& in, const Recording& want, int k) {
    std::vector<float> got;
    for (long r = 0; r < in.rows(); ++r) {
      const RequestInputs frame{static_cast<float>(in.inputs(r, 0)), static_cast<float>(in.inputs(r, 1)),
                                static_cast<float>(in.inputs(r, 2)), static_cast<float>(in.inputs(r, 3))};
      const std::uint8_t status = g.ask(frame, in.timestamps.empty() ? 0.0 : in.timestamps[static_cast<std::size_t>(r)], got);
      // The synthetic inputs have sensor noise: some are clamped, none is non-finite.
      if ((status & ~kStatusClamped) != 0) ++bad_status[k];
      for (int a = 0; a < kAngles; ++a) worst[k] = std::max(worst[k], angle_diff(got[static_cast<std::size_t>(a)], want.angles(r, a)));
    }
  };
  std::thread t([&] { play(right, right_in, right_want, 1); });
  play(left, left_in, left_want, 0);
  t.join();
  INFO("left worst " << worst[0] << " deg, right worst " << worst[1] << " deg");
  // csv writes angles with 6 decimals (data-format.md): that, not the server, bounds the agreement.
  CHECK(worst[0] < 1e-3);
  CHECK(worst[1] < 1e-3);
  CHECK(bad_status[0] == 0);
  CHECK(bad_status[1] == 0);
  // The options matter: the left glove's replies are not the plain predictions.
  Predictor::Stream plain = reference().make_stream();
  std::vector<float> p(kAngles), got;
  V2Client probe(s.port(), left_glove());
  probe.ask({0.9f, 0.1f, 0.5f, 0.3f}, 0.0, got);
  plain.predict(std::array<float, 4>{0.9f, 0.1f, 0.5f, 0.3f}.data(), p.data());
  double differs = 0;
  for (int a = 0; a < kAngles; ++a) differs = std::max(differs, angle_diff(got[static_cast<std::size_t>(a)], p[static_cast<std::size_t>(a)]));
  CHECK(differs > 1.0);
  s.stop();
  REQUIRE(s.wait_exit(10.0) == 0);
  CHECK_THAT(s.read_stdout(), Catch::Contains("protocol v2 connections 3, hellos refused 0"));
}

TEST_CASE("v2: the status byte says clamped, not finite (last value held) and reply held", "[serve][server][v2]") {
  ServerProcess s({"serve", "--model", model_file(), "--port", "0"});
  REQUIRE(s.wait_ready() > 0);
  HelloOptions o = right_glove();
  o.timestamps = true;
  V2Client g(s.port(), o);
  REQUIRE(g.hello.accepted);
  std::vector<float> a, b;
  CHECK(g.ask({0.2f, 0.4f, 0.6f, 0.8f}, 1.0, a) == kStatusOk);
  CHECK(g.ask({2.0f, 0.4f, 0.6f, -1.0f}, 1.05, b) == kStatusClamped);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  CHECK(g.ask({0.2f, nan, 0.6f, 0.8f}, 1.1, b) == kStatusNotFinite);
  CHECK(g.ask({0.2f, 0.4f, 0.6f, 0.8f}, std::numeric_limits<double>::infinity(), b) == kStatusNotFinite);
  CHECK(g.ask({5.0f, nan, 0.6f, 0.8f}, 1.2, b) == (kStatusClamped | kStatusNotFinite));
  // The held value: the NaN input took the last valid one (0.4), so the pose is the first one's
  // with ThumbClosure clamped to 1.
  Predictor::Stream ref = reference().make_stream();
  std::vector<float> want(kAngles);
  ref.predict(std::array<float, 4>{1.0f, 0.4f, 0.6f, 0.8f}.data(), want.data());
  for (int i = 0; i < kAngles; ++i) CHECK(std::abs(b[static_cast<std::size_t>(i)] - want[static_cast<std::size_t>(i)]) < 1e-4);
}

TEST_CASE("v2: an unfinished model's hello and replies carry the unfinished status", "[serve][server][v2]") {
  ScratchDir dir("v2-unfinished");
  TrainedModel m = train_small_fcnn(1);
  m.training["complete"] = false;
  const std::string path = dir / "partial.hrm";
  save_trained_model(path, m);
  ServerProcess s({"serve", "--model", path, "--port", "0", "--allow-incomplete"});
  REQUIRE(s.wait_ready() > 0);
  V2Client g(s.port(), right_glove());
  CHECK(g.hello.accepted);
  CHECK(g.hello.status == kStatusUnfinished);
  std::vector<float> a;
  CHECK(g.ask({0.2f, 0.4f, 0.6f, 0.8f}, 0, a) == kStatusUnfinished);
  // A v1 client gets the same angles and no status: v1 is unchanged.
  TestClient v1(s.port());
  const auto plain = v1_ask(v1, {0.2f, 0.4f, 0.6f, 0.8f});
  CHECK(plain == a);
}

TEST_CASE("v2: bad hellos get an error naming the field and are closed, everyone else is served", "[serve][server][v2]") {
  ServerProcess s({"serve", "--model", model_file(), "--port", "0", "--frame-timeout", "0.5"});
  REQUIRE(s.wait_ready() > 0);
  TestClient v1(s.port());
  V2Client v2(s.port(), left_glove());
  REQUIRE(v2.hello.accepted);
  Predictor::Stream v1_ref = reference().make_stream();
  double t = 0;
  const auto others_ok = [&] {
    std::vector<float> want(kAngles), got;
    const RequestInputs in{0.3f, 0.3f, 0.3f, 0.3f};
    v1_ref.predict(in.data(), want.data());
    const auto v1_got = v1_ask(v1, in);
    for (int a = 0; a < kAngles; ++a) {
      if (std::abs(v1_got[static_cast<std::size_t>(a)] - want[static_cast<std::size_t>(a)]) > 1e-4) return false;
    }
    t += 0.05;
    return v2.ask(in, t, got) == kStatusOk;
  };
  REQUIRE(others_ok());
  const auto refused = [&](const std::vector<std::byte>& bytes, const std::string& field) {
    TestClient c(s.port());
    REQUIRE(c.send_all(bytes.data(), bytes.size()));
    const ServerHello m = V2Client::read_message(c);
    INFO(field << ": " << m.text);
    CHECK(!m.accepted);
    CHECK_THAT(m.text, Catch::StartsWith(field + ": "));
    CHECK(c.closed_by_peer(3.0));
    CHECK(others_ok());
    return m.text;
  };
  const auto hello = [](const HelloOptions& o, std::uint16_t version = 2, std::uint16_t extra = 0) {
    const auto a = encode_hello(o, version, extra);
    return std::vector<std::byte>(a.begin(), a.end());
  };
  HelloOptions plain;
  SECTION("wrong magic") {
    auto b = hello(plain);
    b[6] = std::byte{'X'};
    CHECK_THAT(refused(b, "magic"), Catch::Contains("48 52 FF FF 67 6C 6F 76"));
  }
  SECTION("unknown version") { CHECK_THAT(refused(hello(plain, 3), "version"), Catch::Contains("version 3")); }
  SECTION("reserved flags") { CHECK_THAT(refused(hello(plain, 2, 0x0010), "flags"), Catch::Contains("0x0010")); }
  SECTION("rig") {
    HelloOptions o;
    o.rig = 2;
    CHECK_THAT(refused(hello(o), "rig"), Catch::Contains("not served"));
  }
  SECTION("smoothing out of range") {
    HelloOptions o = left_glove();
    o.beta = 5000;
    CHECK_THAT(refused(hello(o), "beta"), Catch::Contains("out of range"));
    o.beta = 1;
    o.min_cutoff_hz = std::numeric_limits<double>::quiet_NaN();
    refused(hello(o), "min_cutoff");
  }
  SECTION("truncated: stalls past the frame timeout") {
    auto b = hello(plain);
    b.resize(20);
    CHECK_THAT(refused(b, "hello"), Catch::Contains("20 of 32 bytes"));
  }
  SECTION("truncated: half-closed mid-hello") {
    auto b = hello(plain);
    b.resize(12);
    TestClient c(s.port());
    REQUIRE(c.send_all(b.data(), b.size()));
    c.shutdown_send();
    const ServerHello m = V2Client::read_message(c);
    CHECK_THAT(m.text, Catch::StartsWith("hello: ") && Catch::Contains("12 of 32 bytes"));
    CHECK(c.closed_by_peer(3.0));
    CHECK(others_ok());
  }
  SECTION("hello after v1 frames") {
    std::vector<std::byte> b(2 * kRequestBytes);
    encode_request({0.1f, 0.2f, 0.3f, 0.4f}, b.data());
    encode_request({0.1f, 0.2f, 0.3f, 0.4f}, b.data() + kRequestBytes);
    const auto h = hello(plain);
    b.insert(b.end(), h.begin(), h.end());
    TestClient c(s.port());
    REQUIRE(c.send_all(b.data(), b.size()));
    std::vector<std::byte> replies(2 * reply_bytes(kAngles));
    REQUIRE(c.recv_exact(replies.data(), replies.size(), 5.0));  // the two frames are answered
    const ServerHello m = V2Client::read_message(c);
    CHECK_THAT(m.text, Catch::StartsWith("hello: ") && Catch::Contains("after 2 request frame"));
    CHECK(c.closed_by_peer(3.0));
    CHECK(others_ok());
  }
  SECTION("a second hello on a v2 connection") {
    V2Client g(s.port(), right_glove());
    const auto h = hello(plain);
    REQUIRE(g.c.send_all(h.data(), h.size()));
    const ServerHello m = V2Client::read_message(g.c);
    CHECK_THAT(m.text, Catch::StartsWith("hello: ") && Catch::Contains("after 0 request frame"));
    CHECK(g.c.closed_by_peer(3.0));
    CHECK(others_ok());
  }
}

namespace {
// HANDRETARGET_MIXED_LOAD_S seconds (default 2) and HANDRETARGET_MIXED_LOAD_CLIENTS connections
// (default 64): the full run is 60 s (docs/wire-protocol.md has its result).
double env_number(const char* name, double fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::atof(v) : fallback;
}
}  // namespace

TEST_CASE("v2: v1 and v2, left and right connections at once: every reply is its own connection's", "[serve][server][v2]") {
  const double seconds = env_number("HANDRETARGET_MIXED_LOAD_S", 2.0);
  const int clients = static_cast<int>(env_number("HANDRETARGET_MIXED_LOAD_CLIENTS", 64));
  ScratchDir dir("v2-mixed");
  const std::string rec_dir = dir / "sessions";
  ServerProcess s({"serve", "--model", model_file(), "--port", "0", "--max-clients", std::to_string(clients + 4),
                   "--record", rec_dir});
  REQUIRE(s.wait_ready() > 0);
  std::vector<std::string> failures(static_cast<std::size_t>(clients));
  std::vector<long> counts(static_cast<std::size_t>(clients), 0);
  const long rss_start = s.rss_kib();
  // Every connection is made before the clock starts, so what is allocated per connection is in
  // the first memory sample and anything growing per request shows up in the later ones.
  std::latch connected(clients);
  std::atomic<bool> go{false};
  TestClock::time_point end{};
  std::vector<std::thread> threads;
  for (int k = 0; k < clients; ++k) {
    threads.emplace_back([&, k] {
      std::string& failure = failures[static_cast<std::size_t>(k)];
      try {
        const bool v2 = k % 2 == 0;
        const bool left = (k / 2) % 2 == 0;
        HelloOptions o = left ? left_glove() : right_glove();
        // Every connection's own stream of inputs: replies that crossed connections would differ.
        std::mt19937 rng(static_cast<unsigned>(500 + k));
        std::uniform_real_distribution<float> u(0.0f, 1.0f);
        Predictor::Stream ref = v2 ? reference().make_stream(o.filters()) : reference().make_stream();
        std::unique_ptr<V2Client> g;
        std::unique_ptr<TestClient> c;
        try {
          if (v2) {
            g = std::make_unique<V2Client>(s.port(), o);
            if (!g->hello.accepted) failure = "hello refused: " + g->hello.text;
          } else {
            c = std::make_unique<TestClient>(s.port());
          }
        } catch (...) {
          connected.count_down();
          throw;
        }
        connected.count_down();
        while (!go.load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
        std::vector<float> want(kAngles), got;
        for (long n = 0; failure.empty() && TestClock::now() < end; ++n) {
          const RequestInputs in{u(rng), u(rng), u(rng), u(rng)};
          const double t = 0.05 * static_cast<double>(n);
          ref.predict(in.data(), want.data(), t);
          if (v2) {
            if (g->ask(in, t, got) != kStatusOk) failure = "status not ok at " + std::to_string(n);
          } else {
            got = v1_ask(*c, in);
          }
          for (int a = 0; a < kAngles && failure.empty(); ++a) {
            if (!(angle_diff(got[static_cast<std::size_t>(a)], want[static_cast<std::size_t>(a)]) < 1e-3)) {
              failure = "request " + std::to_string(n) + ": angle " + std::to_string(a) + " is not this connection's";
            }
          }
          ++counts[static_cast<std::size_t>(k)];
        }
      } catch (const std::exception& e) {
        failure = e.what();
      }
    });
  }
  connected.wait();
  end = after_s(seconds);
  go = true;
  // RSS once the first requests are through, then until the end: it must stay flat.
  std::this_thread::sleep_for(std::chrono::duration<double>(std::min(0.5, seconds / 4)));
  const long rss_running = s.rss_kib();
  long rss_max = rss_running;
  while (TestClock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    rss_max = std::max(rss_max, s.rss_kib());
  }
  for (auto& t : threads) t.join();
  std::string failed;
  long total = 0;
  for (int k = 0; k < clients; ++k) {
    total += counts[static_cast<std::size_t>(k)];
    if (!failures[static_cast<std::size_t>(k)].empty()) failed += "connection " + std::to_string(k) + ": " + failures[static_cast<std::size_t>(k)] + "\n";
    CHECK(counts[static_cast<std::size_t>(k)] > 0);
  }
  INFO(failed);
  CHECK(failed.empty());
  WARN(clients << " connections for " << seconds << " s: " << total << " requests; server RSS " << rss_start
               << " KiB before they connected, " << rss_running << " KiB once serving all, at most " << rss_max
               << " KiB until the end");
  // Memory flat: the connections' buffers are allocated at connect time, nothing per request.
  if (rss_running > 0) CHECK(rss_max - rss_running < 1024);
  // Recordings complete: once the server has stopped, one file per connection with one row per
  // request, and the sides its hellos named (v1: unspecified).
  s.stop();
  REQUIRE(s.wait_exit(20.0) == 0);
  std::vector<long> recorded, sent(counts);
  std::map<std::string, int> sides;
  for (const auto& e : std::filesystem::directory_iterator(rec_dir)) {
    if (e.path().extension() != ".csv") continue;
    const std::string text = read_file(e.path().string());
    recorded.push_back(static_cast<long>(std::count(text.begin(), text.end(), '\n')) - 1);
    const std::string stem = e.path().stem().string();
    for (const char* side : {"-left-", "-right-", "-unspecified-"}) {
      if (stem.find(side) != std::string::npos) ++sides[side];
    }
  }
  std::sort(recorded.begin(), recorded.end());
  std::sort(sent.begin(), sent.end());
  CHECK(recorded == sent);
  int v1 = 0, left = 0, right = 0;
  for (int k = 0; k < clients; ++k) ++(k % 2 != 0 ? v1 : (k / 2) % 2 == 0 ? left : right);
  CHECK(sides["-unspecified-"] == v1);
  CHECK(sides["-left-"] == left);
  CHECK(sides["-right-"] == right);
}
