// Reliability of handretarget-predict serve against a real server process on loopback
// (RELIABILITY.md S1-S16, M6). Replies are checked against the library's Predictor fed the same
// sanitised inputs. Each test keeps another client connected and checks it is still served.
#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <csignal>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <random>
#include <sstream>
#include <utility>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>

#include "handretarget/data/rotation.h"
#include "handretarget/serve/predictor.h"
#include "handretarget/serve/protocol.h"
#include "handretarget/core/file_io.h"
#include "serve/serve_test_util.h"
#include "serve/server_process.h"

using namespace handretarget;
using namespace handretarget::test;

namespace {

constexpr int kAngles = 27;
constexpr std::size_t kReply = reply_bytes(kAngles);

const std::string& model_file() { return small_fcnn_file(1); }

const Predictor& reference_predictor() {
  static const Predictor p = Predictor::from_file(model_file());
  return p;
}

// What the server must answer on one connection: the library's stream after the input policy.
class Mirror {
 public:
  Mirror() : stream_(reference_predictor()) {}
  std::vector<float> expect(RequestInputs in) {
    sanitizer_.apply(in);
    std::vector<float> out(kAngles);
    stream_.predict(in.data(), out.data());
    return out;
  }

 private:
  Predictor::Stream stream_;
  InputSanitizer sanitizer_;
};

std::vector<std::byte> encode_frames(const std::vector<RequestInputs>& frames) {
  std::vector<std::byte> b(frames.size() * kRequestBytes);
  for (std::size_t i = 0; i < frames.size(); ++i) encode_request(frames[i], b.data() + i * kRequestBytes);
  return b;
}

std::vector<RequestInputs> random_frames(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<RequestInputs> f(n);
  for (auto& x : f) x = {u(rng), u(rng), u(rng), u(rng)};
  return f;
}

// Replies (n * kReply bytes) against a mirror fed frames; also checks every value is finite.
void check_replies(const std::vector<std::byte>& bytes, const std::vector<RequestInputs>& frames, Mirror& mirror) {
  REQUIRE(bytes.size() == frames.size() * kReply);
  std::vector<float> got(kAngles);
  double worst = 0.0;
  bool finite = true;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    decode_reply(bytes.data() + i * kReply, got);
    const std::vector<float> want = mirror.expect(frames[i]);
    for (int a = 0; a < kAngles; ++a) {
      finite = finite && std::isfinite(got[static_cast<std::size_t>(a)]);
      const double d = std::fmod(std::abs(double{got[static_cast<std::size_t>(a)]} - want[static_cast<std::size_t>(a)]), 360.0);
      worst = std::max(worst, std::min(d, 360.0 - d));
    }
  }
  CHECK(finite);
  CHECK(worst < 1e-4);
}

// One request/reply on c, checked; the "other client" every test keeps alive.
bool round_trip_ok(TestClient& c, Mirror& m, unsigned seed) {
  const auto frames = random_frames(1, seed);
  const auto req = encode_frames(frames);
  std::vector<std::byte> reply(kReply);
  if (!c.send_all(req.data(), req.size()) || !c.recv_exact(reply.data(), reply.size(), 2.0)) return false;
  std::vector<float> got(kAngles);
  decode_reply(reply.data(), got);
  const std::vector<float> want = m.expect(frames[0]);
  for (int a = 0; a < kAngles; ++a) {
    if (std::abs(got[static_cast<std::size_t>(a)] - want[static_cast<std::size_t>(a)]) > 1e-3f) return false;
  }
  return true;
}

// The server most cases share: started once, with a short send timeout for the S4 case.
ServerProcess& shared_server() {
  static std::unique_ptr<ServerProcess> s = [] {
    auto p = std::make_unique<ServerProcess>(std::vector<std::string>{
        "serve", "--model", model_file(), "--port", "0", "--max-clients", "100", "--send-timeout", "1"});
    if (p->wait_ready() == 0) FAIL("server did not start: " << p->read_stderr());
    return p;
  }();
  REQUIRE(s->running());
  return *s;
}

// A client that stays connected through a test and must keep being served.
struct Bystander {
  TestClient client;
  Mirror mirror;
  unsigned seed = 1000;
  explicit Bystander(int port) : client(port) { REQUIRE(ok()); }
  bool ok() { return round_trip_ok(client, mirror, seed++); }
};

std::vector<double> timed_round_trips(TestClient& c, int n) {
  std::vector<double> us;
  const auto req = encode_frames(random_frames(1, 5));
  std::vector<std::byte> reply(kReply);
  for (int i = 0; i < n; ++i) {
    const auto t0 = TestClock::now();
    if (!c.send_all(req.data(), req.size()) || !c.recv_exact(reply.data(), reply.size(), 2.0)) break;
    us.push_back(std::chrono::duration<double, std::micro>(TestClock::now() - t0).count());
  }
  std::sort(us.begin(), us.end());
  return us;
}

double p99(const std::vector<double>& sorted) {
  return sorted.empty() ? 1e12 : sorted[std::min(sorted.size() - 1, sorted.size() * 99 / 100)];
}

// The server's descriptor count gets back to before + extra within timeout_s. Not checked where
// the system does not tell (before < 0: Wine has no handle count of another process).
void check_fd_count(const ServerProcess& s, int before, int extra, double timeout_s) {
  if (before < 0) return;
  CHECK(s.wait_fd_count(before + extra, timeout_s) == before + extra);
}

}  // namespace

TEST_CASE("S1: a frame split 10 + 6 bytes gets one reply, only after byte 16", "[serve][server]") {
  ServerProcess& s = shared_server();
  Bystander other(s.port());
  TestClient c(s.port());
  Mirror m;
  const auto frames = random_frames(1, 1);
  const auto b = encode_frames(frames);
  REQUIRE(c.send_all(b.data(), 10));
  CHECK(c.quiet_for(0.15));
  REQUIRE(c.send_all(b.data() + 10, 6));
  std::vector<std::byte> reply(kReply);
  REQUIRE(c.recv_exact(reply.data(), reply.size(), 2.0));
  CHECK(c.quiet_for(0.05));
  check_replies(reply, frames, m);
  CHECK(other.ok());
}

TEST_CASE("S2: 50 frames written one byte at a time equal the batch results", "[serve][server]") {
  ServerProcess& s = shared_server();
  Bystander other(s.port());
  TestClient c(s.port());
  Mirror m;
  const auto frames = random_frames(50, 2);
  const auto b = encode_frames(frames);
  for (std::size_t i = 0; i < b.size(); ++i) REQUIRE(c.send_all(b.data() + i, 1));
  std::vector<std::byte> replies(frames.size() * kReply);
  REQUIRE(c.recv_exact(replies.data(), replies.size(), 5.0));
  check_replies(replies, frames, m);
  CHECK(other.ok());
}

TEST_CASE("S3: 100 pipelined frames in one write give 100 replies in order", "[serve][server]") {
  ServerProcess& s = shared_server();
  Bystander other(s.port());
  TestClient c(s.port());
  Mirror m;
  const auto frames = random_frames(100, 3);
  const auto b = encode_frames(frames);
  REQUIRE(c.send_all(b.data(), b.size()));
  std::vector<std::byte> replies(frames.size() * kReply);
  REQUIRE(c.recv_exact(replies.data(), replies.size(), 5.0));
  CHECK(c.quiet_for(0.05));
  check_replies(replies, frames, m);
  CHECK(other.ok());
}

TEST_CASE("S4: a client that never reads is bounded and closed, others keep low latency", "[serve][server]") {
  ServerProcess& s = shared_server();
  Bystander other(s.port());
  const int fds_before = s.fd_count();
  const long rss_before = s.rss_kib();
  TestClient hog(s.port(), 4096);  // small receive buffer: the server's backlog fills quickly
  const auto chunk = encode_frames(random_frames(256, 4));
  std::size_t sent = 0;
  const auto deadline = after_s(3.0);
  // Write until the server stops reading (our sends stall for 200 ms), at most 64 MiB.
  while (sent < (64u << 20) && TestClock::now() < deadline) {
    const long k = hog.send_some(chunk.data(), chunk.size(), 0.2);
    if (k <= 0) break;
    sent += static_cast<std::size_t>(k);
  }
  INFO("sent " << sent << " bytes before the server stopped reading");
  CHECK(sent < (64u << 20));  // the server did stop reading
  const std::vector<double> rtt = timed_round_trips(other.client, 300);
  CHECK(rtt.size() == 300);
  INFO("bystander p99 " << p99(rtt) << " us while the hog is stalled");
  CHECK(p99(rtt) < 100000.0);  // a stall gate for a loaded CI box (a blocked server takes >= 1 s); typically tens of us
  const long rss_after = s.rss_kib();
  INFO("server RSS " << rss_before << " -> " << rss_after << " KiB");
  CHECK((rss_before > 0 && rss_after > 0));
  CHECK(rss_after - rss_before < 16 * 1024);
  // The send timeout (1 s) closes the hog; its descriptor goes away. Reading from the hog before
  // that would be send progress, so where there is no descriptor count to wait for, sleep past
  // the timeout and its 0.25 s sweep instead.
  if (fds_before >= 0) {
    check_fd_count(s, fds_before, 0, 4.0);
  } else {
    std::this_thread::sleep_for(std::chrono::milliseconds(2000));
  }
  CHECK(hog.closed_by_peer(2.0));
  CHECK(other.ok());
}

TEST_CASE("S5/S6: resets mid-frame and while replies are queued are cleaned up", "[serve][server]") {
  ServerProcess& s = shared_server();
  Bystander other(s.port());
  const int fds_before = s.fd_count();
  SECTION("S5: reset after 7 bytes") {
    TestClient c(s.port());
    const auto b = encode_frames(random_frames(1, 5));
    REQUIRE(c.send_all(b.data(), 7));
    check_fd_count(s, fds_before, 1, 2.0);
    c.reset();
  }
  SECTION("S6: reset with 2000 replies on the way (no SIGPIPE)") {
    for (int round = 0; round < 5; ++round) {
      TestClient c(s.port(), 4096);
      const auto b = encode_frames(random_frames(2000, 6));
      REQUIRE(c.send_all(b.data(), b.size()));
      std::vector<std::byte> first(kReply);
      REQUIRE(c.recv_exact(first.data(), first.size(), 2.0));
      c.reset();
    }
  }
  check_fd_count(s, fds_before, 0, 3.0);
  CHECK(s.running());
  CHECK(s.running_after(0.0));
  CHECK(other.ok());
}

TEST_CASE("S7: NaN, Inf, -1, 2, 1e30 and denormal inputs give the policy's finite outputs", "[serve][server]") {
  ServerProcess& s = shared_server();
  Bystander other(s.port());
  TestClient c(s.port());
  Mirror m;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const float den = std::numeric_limits<float>::denorm_min();
  const std::vector<RequestInputs> frames = {
      {nan, nan, nan, nan},   {0.3f, 0.6f, 0.9f, 0.2f}, {nan, inf, -inf, nan}, {-1.0f, 2.0f, 1e30f, -1e30f},
      {den, -den, 0.5f, den}, {inf, 0.1f, nan, 0.7f},   {-0.0f, 1.0f, 0.0f, 1.0f}};
  const auto b = encode_frames(frames);
  REQUIRE(c.send_all(b.data(), b.size()));
  std::vector<std::byte> replies(frames.size() * kReply);
  REQUIRE(c.recv_exact(replies.data(), replies.size(), 2.0));
  check_replies(replies, frames, m);
  CHECK(other.ok());
}

TEST_CASE("S8: 1 MiB of random bytes: every 16 bytes give a finite reply", "[serve][server]") {
  ServerProcess& s = shared_server();
  Bystander other(s.port());
  TestClient c(s.port());
  std::mt19937 rng(8);
  std::vector<std::byte> garbage(1u << 20);
  for (auto& x : garbage) x = static_cast<std::byte>(rng() & 0xff);
  std::vector<RequestInputs> frames(garbage.size() / kRequestBytes);
  for (std::size_t i = 0; i < frames.size(); ++i) frames[i] = decode_request(garbage.data() + i * kRequestBytes);
  std::vector<std::byte> replies(frames.size() * kReply);
  std::size_t sent = 0, got = 0;
  const auto deadline = after_s(10.0);
  // Write and read at once: 1 MiB of requests is 6.75 MiB of replies.
  while (got < replies.size() && TestClock::now() < deadline) {
    const TestClient::Ready ready = c.wait(true, sent < garbage.size(), remaining_ms(deadline));
    if (!ready.readable && !ready.writable) break;
    if (ready.writable && sent < garbage.size()) {
      const long k = c.try_send(garbage.data() + sent, std::min<std::size_t>(garbage.size() - sent, 8192));
      if (k > 0) sent += static_cast<std::size_t>(k);
    }
    if (ready.readable) {
      const long k = c.try_recv(replies.data() + got, replies.size() - got);
      if (k == -2) break;
      if (k > 0) got += static_cast<std::size_t>(k);
    }
  }
  REQUIRE(got == replies.size());
  Mirror m;
  check_replies(replies, frames, m);
  CHECK(other.ok());
}

TEST_CASE("S10: 64 concurrent clients each get their own correct replies", "[serve][server]") {
  ServerProcess& s = shared_server();
  Bystander other(s.port());
  constexpr int kClients = 64, kRequests = 40;
  std::atomic<int> good{0};
  std::vector<std::vector<double>> rtts(kClients);
  std::vector<std::string> failures(kClients);
  std::vector<std::thread> threads;
  for (int t = 0; t < kClients; ++t) {
    threads.emplace_back([&, t] {
      std::string& failure = failures[static_cast<std::size_t>(t)];
      try {
        TestClient c(s.port());
        Mirror m;  // each client's own stream: replies must not mix between connections
        const auto frames = random_frames(kRequests, 100 + static_cast<unsigned>(t));
        for (int i = 0; i < kRequests && failure.empty(); ++i) {
          std::byte req[16];
          encode_request(frames[static_cast<std::size_t>(i)], req);
          std::byte rep[kReply];
          const auto t0 = TestClock::now();
          if (!c.send_all(req, 16)) failure = "request " + std::to_string(i) + ": send failed";
          if (failure.empty() && !c.recv_exact(rep, kReply, 3.0)) failure = "request " + std::to_string(i) + ": no reply within 3 s";
          rtts[static_cast<std::size_t>(t)].push_back(std::chrono::duration<double, std::micro>(TestClock::now() - t0).count());
          if (!failure.empty()) break;
          std::vector<float> v(kAngles);
          decode_reply(rep, v);
          const auto want = m.expect(frames[static_cast<std::size_t>(i)]);
          for (int a = 0; a < kAngles; ++a) {
            if (!(std::abs(v[static_cast<std::size_t>(a)] - want[static_cast<std::size_t>(a)]) < 1e-3f)) {
              failure = "request " + std::to_string(i) + ": wrong angle " + std::to_string(a);
            }
          }
        }
      } catch (const std::exception& e) {
        failure = e.what();
      }
      if (failure.empty()) ++good;
    });
  }
  for (auto& t : threads) t.join();
  std::string failed;
  for (int t = 0; t < kClients; ++t) {
    if (!failures[static_cast<std::size_t>(t)].empty()) failed += "client " + std::to_string(t) + ": " + failures[static_cast<std::size_t>(t)] + "\n";
  }
  INFO(failed);
  CHECK(good.load() == kClients);
  std::vector<double> all;
  for (const auto& r : rtts) all.insert(all.end(), r.begin(), r.end());
  std::sort(all.begin(), all.end());
  INFO("64-client loopback p99 " << p99(all) << " us");
  // A stall gate, not a latency figure (docs/performance.md has those): 64 client threads share
  // the cores with the rest of ctest, which puts p99 in the tens of milliseconds on a loaded
  // 2-core machine. A server that blocked on one client would take seconds (the shared server's
  // send timeout is 1 s). Under Wine every socket wait of every process is a request to the one
  // wineserver process, which puts p99 near a second with every reply correct (docs/windows.md).
  CHECK(p99(all) < (running_under_wine() ? 2.5e6 : 250000.0));
  CHECK(other.ok());
}

TEST_CASE("S15: a known input gives the predictor's floats as little-endian bytes, bit-exact", "[serve][server]") {
  ServerProcess& s = shared_server();
  TestClient c(s.port());
  const RequestInputs in{0.25f, 0.5f, 0.75f, 0.125f};
  // Request bytes written out by hand: 0.25 = 0x3e800000, 0.5 = 0x3f000000, 0.75 = 0x3f400000, 0.125 = 0x3e000000.
  const unsigned char req[16] = {0, 0, 0x80, 0x3e, 0, 0, 0, 0x3f, 0, 0, 0x40, 0x3f, 0, 0, 0, 0x3e};
  REQUIRE(c.send_all(req, 16));
  std::vector<unsigned char> reply(kReply);
  REQUIRE(c.recv_exact(reply.data(), reply.size(), 2.0));
  Predictor::Stream stream = reference_predictor().make_stream();
  std::vector<float> want(kAngles);
  stream.predict(in.data(), want.data());
  std::vector<unsigned char> golden;
  for (float v : want) {
    const auto u = std::bit_cast<std::uint32_t>(v);
    for (int k = 0; k < 4; ++k) golden.push_back(static_cast<unsigned char>((u >> (8 * k)) & 0xff));
  }
  CHECK(reply == golden);
}

TEST_CASE("S10: the max-clients + 1st client is closed at once, a freed slot is reused", "[serve][server]") {
  ServerProcess s({"serve", "--model", model_file(), "--port", "0", "--max-clients", "4"});
  REQUIRE(s.wait_ready() > 0);
  std::vector<std::unique_ptr<Bystander>> in;
  for (int i = 0; i < 4; ++i) in.push_back(std::make_unique<Bystander>(s.port()));
  TestClient extra(s.port());
  CHECK(extra.closed_by_peer(1.0));
  for (auto& b : in) CHECK(b->ok());
  in.pop_back();
  bool reused = false;
  for (int attempt = 0; attempt < 50 && !reused; ++attempt) {  // the server sees the close shortly
    TestClient again(s.port());
    Mirror m;
    reused = round_trip_ok(again, m, 77);
    if (!reused) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  CHECK(reused);
}

TEST_CASE("S11: a silent connection is closed after the idle timeout, an active one is kept", "[serve][server]") {
  ServerProcess s({"serve", "--model", model_file(), "--port", "0", "--idle-timeout", "0.3"});
  REQUIRE(s.wait_ready() > 0);
  const int fds_before = s.fd_count();
  TestClient silent(s.port());
  TestClient half(s.port());
  const auto b = encode_frames(random_frames(1, 9));
  REQUIRE(half.send_all(b.data(), 5));  // a half-sent frame and then nothing (half-open peer)
  Bystander active(s.port());
  const auto t0 = TestClock::now();
  for (int i = 0; i < 8; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    CHECK(active.ok());
  }
  CHECK(silent.closed_by_peer(1.0));
  CHECK(half.closed_by_peer(1.0));
  const double waited = std::chrono::duration<double>(TestClock::now() - t0).count();
  CHECK(waited < 2.5);
  CHECK(active.ok());
  active.client.reset();
  check_fd_count(s, fds_before, 0, 2.0);
}

namespace {

// S13: stop(s) while 100 frames are in flight: every reply arrives, whole, then the close and exit 0.
void check_stop_drains(const std::function<void(ServerProcess&)>& stop) {
  ServerProcess s({"serve", "--model", model_file(), "--port", "0"});
  REQUIRE(s.wait_ready() > 0);
  TestClient c(s.port());
  const auto frames = random_frames(100, 10);
  const auto b = encode_frames(frames);
  REQUIRE(c.send_all(b.data(), b.size()));
  std::vector<std::byte> replies(frames.size() * kReply);
  REQUIRE(c.recv_exact(replies.data(), kReply, 2.0));  // the server has read (some of) them
  stop(s);
  std::size_t got = kReply;
  std::size_t rest = 0;
  CHECK(c.closed_by_peer(3.0, &rest));
  got += rest;
  CHECK(got % kReply == 0);  // never half a reply
  CHECK(got == frames.size() * kReply);  // 1600 bytes arrive in one segment: all were in flight
  const auto code = s.wait_exit(5.0);
  REQUIRE(code.has_value());
  CHECK(*code == 0);
  CHECK_THAT(s.stdout_text() + s.read_stderr(0.2), Catch::Contains("listening"));
}

}  // namespace

TEST_CASE("S13: SIGTERM (Ctrl+C on Windows) while serving answers the frames received, closes and exits 0",
          "[serve][server]") {
  check_stop_drains([](ServerProcess& s) { s.stop(); });
}

TEST_CASE("S13: SIGHUP drains like SIGTERM", "[serve][server]") {
#ifdef _WIN32
  // Its Windows counterpart, closing the console (CTRL_CLOSE_EVENT), takes the same path in
  // platform_windows.cpp, but no program can send it to another.
  WARN("SKIPPED: SIGHUP is POSIX; a test cannot close another process's console on Windows");
#else
  // SIGHUP (the terminal closed) used to kill the server with replies still queued.
  check_stop_drains([](ServerProcess& s) { s.signal(SIGHUP); });
#endif
}

TEST_CASE("S13: a second signal forces exit while a stuck client blocks the drain", "[serve][server]") {
  ServerProcess s({"serve", "--model", model_file(), "--port", "0", "--drain-timeout", "30", "--send-timeout", "30"});
  REQUIRE(s.wait_ready() > 0);
  TestClient hog(s.port(), 4096);
  const auto chunk = encode_frames(random_frames(256, 11));
  const auto deadline = after_s(3.0);
  while (TestClock::now() < deadline) {
    if (hog.send_some(chunk.data(), chunk.size(), 0.2) <= 0) break;
  }
  s.interrupt();
  CHECK(s.running_after(0.3));  // still draining: the hog holds unsent replies
  s.interrupt();
  const auto code = s.wait_exit(3.0);
  REQUIRE(code.has_value());
  CHECK(*code != 0);
}

TEST_CASE("S14: a second server on a used port fails clearly, a restart binds at once", "[serve][server]") {
  auto first = std::make_unique<ServerProcess>(std::vector<std::string>{"serve", "--model", model_file(), "--port", "0"});
  const int port = first->wait_ready();
  REQUIRE(port > 0);
  {
    // Traffic, so the server's closed connection can leave a TIME_WAIT socket on the port.
    Bystander b(port);
    CHECK(b.ok());
  }
  ServerProcess second({"serve", "--model", model_file(), "--port", std::to_string(port)});
  const auto code = second.wait_exit(5.0);
  REQUIRE(code.has_value());
  CHECK(*code != 0);
  const std::string err = second.read_stderr();
  // Linux's words on Windows too (Winsock's own: "Only one usage of each socket address ...").
  CHECK_THAT(err, Catch::Contains("error: cannot listen on 127.0.0.1:" + std::to_string(port) +
                                  ": Address already in use (port in use: is another server running?"));
  first->stop();
  REQUIRE(first->wait_exit(5.0) == std::optional<int>(0));
  first.reset();
  ServerProcess restarted({"serve", "--model", model_file(), "--port", std::to_string(port)});
  CHECK(restarted.wait_ready() == port);
}

TEST_CASE("M6: bad, missing, truncated, corrupt or wrong-version model files stop start-up", "[serve][server]") {
  const std::string good = read_file(model_file());
  const std::string dir = serve_temp_dir().string();
  auto write = [](const std::string& path, const std::string& bytes) {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  };
  std::string corrupt = good;
  corrupt[corrupt.size() - 5] = static_cast<char>(corrupt[corrupt.size() - 5] ^ 0x10);
  std::string version = good;
  version[8] = static_cast<char>(7);
  write(dir + "/m6_truncated.hrm", good.substr(0, good.size() * 2 / 3));
  write(dir + "/m6_corrupt.hrm", corrupt);
  write(dir + "/m6_version.hrm", version);
  write(dir + "/m6_empty.hrm", "");
  for (const std::string name : {"m6_missing.hrm", "m6_truncated.hrm", "m6_corrupt.hrm", "m6_version.hrm", "m6_empty.hrm"}) {
    const std::string path = dir + "/" + name;
    ServerProcess s({"serve", "--model", path, "--port", "0"});
    const auto code = s.wait_exit(5.0);
    INFO(name);
    REQUIRE(code.has_value());
    CHECK(*code != 0);
    CHECK_THAT(s.read_stderr(), Catch::Contains(path));
    CHECK_THAT(s.stdout_text(), !Catch::Contains("listening"));
  }
}

TEST_CASE("serve refuses a non-loopback host without --allow-remote", "[serve][server]") {
  ServerProcess s({"serve", "--model", model_file(), "--host", "0.0.0.0", "--port", "0"});
  const auto code = s.wait_exit(5.0);
  REQUIRE(code.has_value());
  CHECK(*code != 0);
  CHECK_THAT(s.read_stderr(), Catch::Contains("--allow-remote"));
}

TEST_CASE("S16: busy polling answers the same bytes as blocking and stops spinning when idle", "[serve][server]") {
  ServerProcess spin({"serve", "--model", model_file(), "--port", "0", "--busy-poll", "2000"});
  ServerProcess block({"serve", "--model", model_file(), "--port", "0", "--busy-poll", "0"});
  REQUIRE(spin.wait_ready() > 0);
  REQUIRE(block.wait_ready() > 0);
  TestClient a(spin.port());
  TestClient b(block.port());
  const auto req = encode_frames(random_frames(200, 77));
  std::vector<std::byte> ra(200 * kReply), rb(200 * kReply);
  for (std::size_t i = 0; i < 200; ++i) {  // one frame at a time, as a tight-loop client sends
    REQUIRE(a.send_all(req.data() + 16 * i, 16));
    REQUIRE(a.recv_exact(ra.data() + kReply * i, kReply, 2.0));
    REQUIRE(b.send_all(req.data() + 16 * i, 16));
    REQUIRE(b.recv_exact(rb.data() + kReply * i, kReply, 2.0));
  }
  CHECK(ra == rb);
  // Idle with a connection open: after its 2 ms spin the server sleeps in epoll. Spinning on
  // would use ~1 s of CPU in this second; the sweep timer wakes it 4 times a second.
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const double before = spin.cpu_seconds();
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  const double used = spin.cpu_seconds() - before;
  INFO("CPU used by an idle busy-polling server in 1 s: " << used << " s");
  CHECK(used < 0.2);
  // And it still answers after sleeping.
  std::vector<std::byte> one(kReply);
  REQUIRE(a.send_all(req.data(), 16));
  CHECK(a.recv_exact(one.data(), kReply, 2.0));
  spin.stop();
  const auto code = spin.wait_exit(5.0);
  REQUIRE(code.has_value());
  CHECK(*code == 0);
}

TEST_CASE("serve rejects a negative or huge --busy-poll with a usage error", "[serve][server]") {
  for (const char* v : {"-1", "2e6", "nan"}) {
    ServerProcess s({"serve", "--model", model_file(), "--port", "0", "--busy-poll", v});
    const auto code = s.wait_exit(5.0);
    REQUIRE(code.has_value());
    CHECK(*code == 2);
    CHECK_THAT(s.read_stderr(), Catch::Contains("--busy-poll"));
  }
}

TEST_CASE("serve refuses NaN, infinite, negative and over-a-day durations, naming the option and range", "[serve][server]") {
  // inf, 1e300 and 1e12 used to overflow the conversion to a clock duration and close every
  // connection within a second; nan silently disabled the idle timeout.
  for (const char* opt : {"--idle-timeout", "--frame-timeout", "--send-timeout", "--drain-timeout"}) {
    for (const char* v : {"nan", "inf", "1e300", "1e12", "86400.5", "-1"}) {
      ServerProcess s({"serve", "--model", model_file(), "--port", "0", opt, v});
      const auto code = s.wait_exit(5.0);
      INFO(opt << " " << v);
      REQUIRE(code.has_value());
      CHECK(*code == 2);
      CHECK_THAT(s.read_stderr(), Catch::Contains(std::string(opt) + ": ") && Catch::Contains("0..86400"));
      CHECK_THAT(s.stdout_text(), !Catch::Contains("listening"));
    }
  }
}

TEST_CASE("serve refuses --max-clients outside 1..10000 with a usage error, not std::bad_alloc", "[serve][server]") {
  for (const char* v : {"0", "-3", "10001", "2000000000"}) {
    ServerProcess s({"serve", "--model", model_file(), "--port", "0", "--max-clients", v});
    const auto code = s.wait_exit(5.0);
    INFO("--max-clients " << v);
    REQUIRE(code.has_value());
    CHECK(*code == 2);
    const std::string err = s.read_stderr();
    CHECK_THAT(err, Catch::Contains("--max-clients") && Catch::Contains("1..10000"));
    CHECK_THAT(err, !Catch::Contains("bad_alloc"));
  }
}

TEST_CASE("S11: day-long timeouts (86400 s, the maximum) keep silent and half-sent connections open", "[serve][server]") {
  ServerProcess s({"serve", "--model", model_file(), "--port", "0", "--idle-timeout", "86400", "--frame-timeout", "86400",
                   "--send-timeout", "86400", "--drain-timeout", "86400"});
  REQUIRE(s.wait_ready() > 0);
  TestClient silent(s.port());
  TestClient half(s.port());
  const auto frames = random_frames(1, 12);
  const auto b = encode_frames(frames);
  REQUIRE(half.send_all(b.data(), 5));
  CHECK(silent.quiet_for(1.5));  // an overflowed deadline closed these within a second
  CHECK(half.quiet_for(0.1));
  REQUIRE(half.send_all(b.data() + 5, b.size() - 5));
  std::vector<std::byte> reply(kReply);
  REQUIRE(half.recv_exact(reply.data(), reply.size(), 2.0));
  Mirror m;
  check_replies(reply, frames, m);
  Mirror ms;
  CHECK(round_trip_ok(silent, ms, 13));
}

namespace {

// Slow-loris: sends one byte of a frame every every_s seconds (15 at most, so never a whole
// frame) until the server closes c, calling tick(i) after each byte. Returns the seconds until
// the close, or -1 if c stayed open.
double dribble_until_closed(TestClient& c, double every_s, const std::function<void(int)>& tick) {
  const auto b = encode_frames(random_frames(1, 14));
  const auto t0 = TestClock::now();
  for (int i = 0; i < 15; ++i) {
    c.send_all(b.data() + i, 1, 0.5);
    if (c.closed_by_peer(every_s)) return std::chrono::duration<double>(TestClock::now() - t0).count();
    tick(i);
  }
  return -1.0;
}

}  // namespace

TEST_CASE("S11: bytes that complete no request do not hold off the idle timeout", "[serve][server]") {
  // Frame timeout off, so only the idle timeout (0.6 s from the connect) can close the dribbler.
  ServerProcess s({"serve", "--model", model_file(), "--port", "0", "--idle-timeout", "0.6", "--frame-timeout", "0"});
  REQUIRE(s.wait_ready() > 0);
  TestClient dribbler(s.port());
  Bystander active(s.port());
  // One byte per 0.15 s: a frame would take 2.4 s.
  const double waited = dribble_until_closed(dribbler, 0.15, [&](int) { CHECK(active.ok()); });
  CHECK(waited > 0.5);
  CHECK(waited < 1.6);  // 0.6 s plus the 0.15 s sweep tick, with room for a loaded machine
  CHECK(active.ok());
}

TEST_CASE("S17: a frame begun and not finished within --frame-timeout is closed as stalled, slow whole requests are kept",
          "[serve][server]") {
  ServerProcess s({"serve", "--model", model_file(), "--port", "0", "--frame-timeout", "0.5"});
  REQUIRE(s.wait_ready() > 0);
  TestClient dribbler(s.port());
  Bystander slow(s.port());
  // One byte per 0.2 s (a frame would take 3.2 s); one whole request per 0.4 s is a slow client,
  // not a stalled one.
  const double waited = dribble_until_closed(dribbler, 0.2, [&](int i) {
    if (i % 2 == 1) CHECK(slow.ok());
  });
  CHECK(waited > 0.45);
  CHECK(waited < 1.5);
  // A frame split 8 + 8 with a pause under the timeout is still answered.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  TestClient split(s.port());
  const auto frames = random_frames(1, 16);
  const auto f = encode_frames(frames);
  REQUIRE(split.send_all(f.data(), 8));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  REQUIRE(split.send_all(f.data() + 8, 8));
  std::vector<std::byte> reply(kReply);
  REQUIRE(split.recv_exact(reply.data(), reply.size(), 2.0));
  Mirror m;
  check_replies(reply, frames, m);
  CHECK(slow.ok());
  s.stop();
  REQUIRE(s.wait_exit(5.0) == std::optional<int>(0));
  CHECK_THAT(s.read_stdout(), Catch::Contains(" 1 stalled mid-frame"));
}

TEST_CASE("S10: with every slot taken, the connection longest without a request is replaced, active ones never are",
          "[serve][server]") {
  ServerProcess s({"serve", "--model", model_file(), "--port", "0", "--max-clients", "2"});
  REQUIRE(s.wait_ready() > 0);
  TestClient idle(s.port());
  Bystander active(s.port());  // its round trip also means the server has accepted idle, queued first
  TestClient newcomer(s.port());
  Mirror m;
  CHECK(round_trip_ok(newcomer, m, 31));
  CHECK(idle.closed_by_peer(1.0));
  CHECK(active.ok());
  // Both holders completed a request within the last second: the next one is refused.
  TestClient extra(s.port());
  CHECK(extra.closed_by_peer(1.0));
  CHECK(active.ok());
  CHECK(round_trip_ok(newcomer, m, 32));
  s.stop();
  REQUIRE(s.wait_exit(5.0) == std::optional<int>(0));
  const std::string out = s.read_stdout();
  CHECK_THAT(out, Catch::Contains("(1 refused over max-clients, 1 replaced by a newcomer,"));
}

TEST_CASE("S18: while slow-loris connections hold every slot, a new client is served within a second", "[serve][server]") {
  // Scaled down from the report (62 connections, a byte every 5 s, 64 slots): 6 of 8 slots, a
  // byte every 0.25 s, each attacker reconnecting at once when closed. Loopback, 4 s at most.
  ServerProcess s({"serve", "--model", model_file(), "--port", "0", "--max-clients", "8"});
  REQUIRE(s.wait_ready() > 0);
  const int port = s.port();
  Bystander a(port), b(port);
  std::atomic<bool> stop{false};
  std::atomic<int> reconnects{0};
  std::thread attacker([&] {
    std::vector<std::unique_ptr<TestClient>> conns;
    for (int i = 0; i < 6; ++i) conns.push_back(std::make_unique<TestClient>(port));
    const auto end = after_s(4.0);
    const char byte = 0x3f;
    while (!stop && TestClock::now() < end) {
      for (auto& c : conns) {
        if (c->readable(0)) {  // an attacker never gets a reply: readable means closed
          try {
            c = std::make_unique<TestClient>(port);
            ++reconnects;
          } catch (const std::exception&) {
          }
          continue;
        }
        c->send_all(&byte, 1, 0.1);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // all 8 slots now taken
  int served = 0, trials = 0;
  const auto end = after_s(2.5);
  while (TestClock::now() < end) {
    CHECK(a.ok());  // the bystanders stream as a glove does, so they are never the ones replaced
    CHECK(b.ok());
    const auto t0 = TestClock::now();
    TestClient n(port);
    Mirror m;
    const bool ok = round_trip_ok(n, m, 500 + static_cast<unsigned>(trials));
    const double took = std::chrono::duration<double>(TestClock::now() - t0).count();
    INFO("trial " << trials << ": served " << ok << " in " << took << " s");
    CHECK(ok);
    CHECK(took < 1.0);
    served += ok && took < 1.0;
    ++trials;
    for (int i = 0; i < 3 && ok; ++i) CHECK(round_trip_ok(n, m, 600 + static_cast<unsigned>(i)));  // and kept
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
  }
  stop = true;
  attacker.join();
  INFO("attacker reconnects " << reconnects.load());
  CHECK(trials >= 3);
  CHECK(served == trials);
  CHECK(a.ok());
  CHECK(b.ok());
}

TEST_CASE("S19: at the descriptor limit extra clients are closed at once, and one is served again after a leave",
          "[serve][server]") {
#ifdef _WIN32
  WARN("SKIPPED: RLIMIT_NOFILE is POSIX; Windows has no per-process limit on sockets (platform.h)");
  return;
#endif
  if (ServerProcess::kSanitizerBuild) {
    // At the limit the sanitizer runtime itself fails: UBSan's vptr check probes memory through
    // a pipe, which cannot be opened there, and reports a valid object as having "an invalid
    // vptr" (seen on an error_code comparison), stopping the server. The Release build runs it.
    WARN("SKIPPED: at the descriptor limit the sanitizer runtime cannot open its own pipes");
    return;
  }
  // RLIMIT_NOFILE 24: about 10 descriptors for the server itself, so at most ~14 clients fit.
  // Before the spare-descriptor fix the extra clients were connected (in the listen queue) and
  // never answered or closed.
  ServerProcess s({"serve", "--model", model_file(), "--port", "0"}, 24);
  REQUIRE(s.wait_ready() > 0);
  struct Probe {
    TestClient client;
    Mirror mirror;
    explicit Probe(int port) : client(port) {}
  };
  std::vector<std::unique_ptr<Probe>> served;
  int closed = 0, hung = 0;
  for (int i = 0; i < 24 && hung == 0; ++i) {
    auto p = std::make_unique<Probe>(s.port());
    const auto frames = random_frames(1, 40 + static_cast<unsigned>(i));
    const auto req = encode_frames(frames);
    std::vector<std::byte> reply(kReply);
    if (p->client.send_all(req.data(), req.size(), 1.0) && p->client.recv_exact(reply.data(), reply.size(), 1.0)) {
      check_replies(reply, frames, p->mirror);
      served.push_back(std::move(p));
    } else if (p->client.closed_by_peer(0.5)) {
      ++closed;
    } else {
      ++hung;
    }
  }
  INFO("served " << served.size() << ", closed at once " << closed << ", hung " << hung);
  CHECK(hung == 0);
  CHECK(closed >= 5);
  CHECK(served.size() >= 4);
  for (std::size_t i = 1; i < served.size(); ++i) CHECK(round_trip_ok(served[i]->client, served[i]->mirror, 70));
  served.front()->client.reset();
  bool reused = false;
  for (int attempt = 0; attempt < 50 && !reused; ++attempt) {  // once the server has seen the reset
    TestClient again(s.port());
    Mirror m;
    reused = round_trip_ok(again, m, 71);
    if (!reused) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  CHECK(reused);
  s.stop();
  REQUIRE(s.wait_exit(5.0) == std::optional<int>(0));
  CHECK_THAT(s.read_stderr(), Catch::Contains("open-file limit is 24 descriptors"));
  CHECK_THAT(s.read_stdout(), Catch::Matches("(.|\n)* [1-9][0-9]* refused out of descriptors(.|\n)*"));
}

#ifdef HANDRETARGET_LOADGEN_BIN
namespace {
// Runs the program to its end (60 s at most); its exit status and everything it printed,
// stdout then stderr.
std::pair<int, std::string> run_program(const std::string& bin, const std::vector<std::string>& args) {
  ChildProcess p(bin, args);
  const auto deadline = after_s(60.0);
  std::string out, err;
  while (p.read_some(ChildProcess::Stream::kStdout, out, deadline) && TestClock::now() < deadline) {
  }
  while (p.read_some(ChildProcess::Stream::kStderr, err, deadline) && TestClock::now() < deadline) {
  }
  const auto code = p.wait_exit(std::max(0.0, std::chrono::duration<double>(deadline - TestClock::now()).count()));
  std::string text = out + err;
  std::erase(text, '\r');  // a Windows console program's text output ends lines with CRLF
  return {code.value_or(-1), text};
}

std::vector<std::string> words(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> w;
  for (std::string x; in >> x;) w.push_back(x);
  return w;
}
}  // namespace

TEST_CASE("loadgen: blocking and event-loop clients report every request and no bad value", "[serve][server]") {
  ServerProcess& s = shared_server();
  const std::string bin = HANDRETARGET_LOADGEN_BIN;
  const std::string port = "--port " + std::to_string(s.port());
  // Under Wine two spinning event-loop threads starve the wineserver that every one of their
  // polls goes through (2 of 4 clients done in 30 s, measured): without --spin there.
  for (const std::string mode : {"", "--threads 1", running_under_wine() ? "--threads 2" : "--threads 2 --spin"}) {
    const std::string args = port + " --clients 4 --requests 300 --warmup 20 " + mode + " --timeout 30";
    const auto [status, out] = run_program(bin, words(args));
    INFO(args << "\n" << out);
    CHECK(status == 0);
    CHECK_THAT(out, Catch::Contains("clients 4 on"));
    CHECK_THAT(out, Catch::Contains("non-finite values 0"));
    CHECK_THAT(out, Catch::Matches("(.|\n)*rtt_us p50 [0-9.]+ p90 [0-9.]+ p99 [0-9.]+ max [0-9.]+; [0-9]+ requests/s(.|\n)*"));
  }
  const auto [status, out] = run_program(bin, words(port + " --clients 2 --spin"));
  CHECK(status == 2);
  CHECK_THAT(out, Catch::Contains("--spin needs --threads"));
  // inf used to overflow the deadline and end the run at once as "timed out" (status 3).
  for (const char* t : {"inf", "nan", "0", "1e12"}) {
    const auto [st, o] = run_program(bin, words(port + " --timeout " + t));
    INFO("--timeout " << t << ": " << o);
    CHECK(st == 2);
    CHECK_THAT(o, Catch::Contains("--timeout") && Catch::Contains("86400"));
  }
}
#endif

TEST_CASE("serve --smooth --mirror: the first reply is the mirrored prediction, the next is filtered", "[serve][server]") {
  ServerProcess s({"serve", "--model", model_file(), "--port", "0", "--smooth", "1,0", "--mirror"});
  REQUIRE(s.wait_ready() > 0);
  TestClient c(s.port());
  const RequestInputs a{0.0f, 0.0f, 0.0f, 0.0f}, b{1.0f, 1.0f, 1.0f, 1.0f};
  const auto ask = [&](const RequestInputs& in) {
    unsigned char req[kRequestBytes];
    encode_request(in, reinterpret_cast<std::byte*>(req));
    REQUIRE(c.send_all(req, sizeof req));
    std::vector<unsigned char> reply(kReply);
    REQUIRE(c.recv_exact(reply.data(), reply.size(), 2.0));
    std::vector<float> out(kAngles);
    decode_reply(reinterpret_cast<const std::byte*>(reply.data()), out);
    return out;
  };
  const auto plain = [&](const RequestInputs& in) {
    Predictor::Stream stream = reference_predictor().make_stream();
    std::vector<float> out(kAngles);
    stream.predict(in.data(), out.data());
    mirror_angles_deg(out.data(), kAngles);
    return out;
  };
  const std::vector<float> want_a = plain(a), want_b = plain(b);
  CHECK(ask(a) == want_a);  // the filter's first frame passes through; the mirror is exact
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  // About 0.2 s later at a 1 Hz cut-off the filter moves ~56% of the way (1 / (1 + 1 / (2 pi 0.2))):
  // never all of it, never none. Per joint, on the joints the two poses differ by over a degree.
  const std::vector<float> got = ask(b);
  int checked = 0;
  for (int j = 0; j < kAngles / 3; ++j) {
    const auto m = [j](const std::vector<float>& v) { return unity_euler_to_matrix({v[3 * j], v[3 * j + 1], v[3 * j + 2]}); };
    const double ab = geodesic_angle_deg(m(want_a), m(want_b));
    if (ab < 1.0) continue;
    ++checked;
    const double to_b = geodesic_angle_deg(m(got), m(want_b));
    INFO("joint " << j << ": a-b " << ab << " deg, reply-b " << to_b << " deg");
    CHECK(to_b > 0.02 * ab);
    CHECK(to_b < 0.98 * ab);
  }
  CHECK(checked > 0);
}
