// handretarget-predict view --serve against real sockets on 127.0.0.1: the page's files as
// written, the port claimed exclusively, only the printed name and port answered (DNS
// rebinding), and every limit (header lines, header bytes, bodies, other methods, slow clients,
// connection count) holding with memory flat and other clients served. Every loop is bounded.
#include <sys/socket.h>
#include <netinet/in.h>
#include <arpa/inet.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>

#include "handretarget/core/file_io.h"
#include "handretarget/data/csv.h"
#include "handretarget/data/synthetic.h"
#include "serve/serve_test_util.h"
#include "serve/server_process.h"
#include "support/scratch_dir.h"

using namespace handretarget;
using namespace handretarget::test;
namespace fs = std::filesystem;

namespace {

std::string bytes_of(const fs::path& p) { return read_file(p.string()); }

// A running `view --serve`: a recording, the small test model, stand-in bundle files (the real
// bundle needs node at build time; the server serves whatever files view wrote).
class Viewer {
 public:
  explicit Viewer(const std::string& name, std::vector<std::string> extra = {}, int port = 0)
      : dir_("view-serve-" + name) {
    const fs::path assets = dir_.path() / "assets";
    fs::create_directories(assets);
    for (const char* f : {"index.html", "viewer.js", "ort-wasm.js"}) {
      std::ofstream(assets / f) << "// stand-in " << f << "\n";
    }
    ::setenv("HANDRETARGET_VIEWER_ASSETS", assets.c_str(), 1);
    write_recording(dir_ / "rec.csv", synthesize({.fingers = 3, .rows = 50, .seed = 2}));
    std::vector<std::string> args = {"view",  "--model", small_fcnn_file(1), "--data", dir_ / "rec.csv",
                                     "--out", page(),    "--serve",          "--port", std::to_string(port)};
    args.insert(args.end(), extra.begin(), extra.end());
    process_ = std::make_unique<ServerProcess>(args);
    port_ = wait_url();
  }
  int port() const { return port_; }
  std::string page() const { return dir_ / "page"; }
  ServerProcess& process() { return *process_; }
  std::string host() const { return "127.0.0.1:" + std::to_string(port_); }

 private:
  int wait_url() {
    const auto deadline = after_s(30.0);
    static const std::regex url(R"(on http://127\.0\.0\.1:(\d+)/index\.html)");
    while (TestClock::now() < deadline) {
      const bool open = process_->process().read_some(ChildProcess::Stream::kStdout, out_, deadline);
      std::smatch m;
      if (std::regex_search(out_, m, url)) return std::stoi(m[1]);
      if (!open) break;
    }
    return 0;
  }
  ScratchDir dir_;
  std::unique_ptr<ServerProcess> process_;
  std::string out_;
  int port_ = 0;
};

struct Response {
  int status = 0;
  std::string head;  // status line and headers
  std::string body;
  bool closed = false;  // the server closed the connection after it
};

// Reads one response (Content-Length bodies only; HEAD: no body) within timeout_s. in: bytes
// received beyond earlier responses on this connection (pipelining), and left beyond this one.
std::optional<Response> read_response(TestClient& c, std::string& in, bool head_request = false,
                                      double timeout_s = 5.0) {
  const auto deadline = after_s(timeout_s);
  std::size_t end = std::string::npos;
  char buf[65536];
  while ((end = in.find("\r\n\r\n")) == std::string::npos) {
    if (!c.readable(remaining_ms(deadline))) return std::nullopt;
    const long k = c.try_recv(buf, sizeof buf);
    if (k < 0) return std::nullopt;
    in.append(buf, static_cast<std::size_t>(k));
  }
  Response r;
  r.head = in.substr(0, end + 2);
  r.body = in.substr(end + 4);
  in.clear();
  r.status = std::stoi(r.head.substr(9, 3));
  std::smatch m;
  static const std::regex length(R"(Content-Length: (\d+)\r\n)");
  REQUIRE(std::regex_search(r.head, m, length));
  const std::size_t want = head_request ? 0 : std::stoul(m[1]);
  if (r.body.size() > want) {
    in = r.body.substr(want);
    r.body.resize(want);
  }
  while (r.body.size() < want) {
    if (!c.readable(remaining_ms(deadline))) return std::nullopt;
    const long k = c.try_recv(buf, std::min(sizeof buf, want - r.body.size()));
    if (k < 0) return std::nullopt;
    r.body.append(buf, static_cast<std::size_t>(k));
  }
  r.closed = r.head.find("Connection: close\r\n") != std::string::npos;
  return r;
}

// The only (or first) response on a connection.
std::optional<Response> read_response(TestClient& c, bool head_request = false, double timeout_s = 5.0) {
  std::string in;
  return read_response(c, in, head_request, timeout_s);
}

std::string get(const std::string& path, const std::string& host, const std::string& extra = "") {
  return "GET " + path + " HTTP/1.1\r\nHost: " + host + "\r\nUser-Agent: test\r\nAccept: */*\r\n" + extra + "\r\n";
}

// One request on a fresh connection.
std::optional<Response> fetch(int port, const std::string& request, bool head_request = false) {
  TestClient c(port);
  if (!c.send_all(request.data(), request.size())) return std::nullopt;
  return read_response(c, head_request);
}

int status_of(int port, const std::string& request) {
  const auto r = fetch(port, request);
  return r ? r->status : 0;
}

}  // namespace

TEST_CASE("view --serve: the page's files as written, by GET and HEAD, kept alive and pipelined",
          "[serve][view]") {
  Viewer v("files");
  REQUIRE(v.port() > 0);
  const fs::path page = v.page();
  for (const char* f : {"index.html", "viewer.js", "ort-wasm.js", "data.js", "model.js"}) {
    INFO(f);
    const auto r = fetch(v.port(), get(std::string("/") + f, v.host()));
    REQUIRE(r);
    CHECK(r->status == 200);
    CHECK(r->body == bytes_of(page / f));
    CHECK_THAT(r->head, Catch::Contains("Content-Type: text/"));
    CHECK_THAT(r->head, Catch::Contains("Cross-Origin-Resource-Policy: same-origin"));
  }
  CHECK(fetch(v.port(), get("/", v.host()))->body == bytes_of(page / "index.html"));
  CHECK(fetch(v.port(), get("/data.js?v=2", "localhost:" + std::to_string(v.port())))->body ==
        bytes_of(page / "data.js"));
  const auto head = fetch(v.port(), "HEAD /data.js HTTP/1.1\r\nHost: " + v.host() + "\r\n\r\n", true);
  REQUIRE(head);
  CHECK(head->status == 200);
  CHECK_THAT(head->head, Catch::Contains("Content-Length: " + std::to_string(bytes_of(page / "data.js").size())));
  CHECK(head->body.empty());
  // Not the page's: 404, whatever the spelling; the marker file is not served either.
  for (const char* path : {"/rec.csv", "/../rec.csv", "/%2e%2e/rec.csv", "/.handretarget-view", "//etc/passwd",
                           "/page/index.html", "index.html"}) {
    INFO(path);
    CHECK(status_of(v.port(), get(path, v.host())) == 404);
  }
  // Three requests on one connection, two of them in one write.
  TestClient c(v.port());
  std::string pending;
  const std::string one = get("/model.js", v.host());
  REQUIRE(c.send_all(one.data(), one.size()));
  auto r1 = read_response(c, pending);
  REQUIRE(r1);
  CHECK((r1->status == 200 && !r1->closed));
  const std::string two = get("/index.html", v.host()) + get("/data.js", v.host());
  REQUIRE(c.send_all(two.data(), two.size()));
  auto r2 = read_response(c, pending);
  auto r3 = read_response(c, pending);
  REQUIRE(r2);
  REQUIRE(r3);
  CHECK(r2->body == bytes_of(page / "index.html"));
  CHECK(r3->body == bytes_of(page / "data.js"));
}

TEST_CASE("view --serve answers only its own name and port: DNS rebinding and other sites are refused",
          "[serve][view]") {
  Viewer v("host");
  REQUIRE(v.port() > 0);
  const std::string p = std::to_string(v.port());
  const std::string other = std::to_string(v.port() == 65535 ? 1 : v.port() + 1);
  CHECK(status_of(v.port(), get("/data.js", "127.0.0.1:" + p)) == 200);
  CHECK(status_of(v.port(), get("/data.js", "LOCALHOST:" + p)) == 200);
  for (const std::string& host : std::vector<std::string>{"evil.example:" + p, "evil.example", "127.0.0.1", "localhost", "127.0.0.1:" + other,
                                 "127.0.0.2:" + p, "[::1]:" + p, "127.0.0.1:" + p + ".evil.example", "", "0.0.0.0:" + p}) {
    INFO("Host: " << host);
    const auto r = fetch(v.port(), get("/data.js", host));
    REQUIRE(r);
    CHECK(r->status == 403);
    CHECK_THAT(r->body, Catch::Contains("answers only requests for 127.0.0.1:" + p + " or localhost:" + p));
    CHECK(r->body.find("HR_DATA") == std::string::npos);
  }
  // No Host at all, and two of them.
  CHECK(status_of(v.port(), "GET /data.js HTTP/1.1\r\n\r\n") == 403);
  CHECK(status_of(v.port(), "GET /data.js HTTP/1.0\r\n\r\n") == 403);
  CHECK(status_of(v.port(), "GET /data.js HTTP/1.1\r\nHost: 127.0.0.1:" + p + "\r\nHost: evil.example\r\n\r\n") == 403);
  // A <script src> or fetch from another site's page: the browser says so.
  for (const char* site : {"cross-site", "same-site"}) {
    CHECK(status_of(v.port(), get("/data.js", v.host(), std::string("Sec-Fetch-Site: ") + site + "\r\n")) == 403);
  }
  for (const char* site : {"same-origin", "none"}) {
    CHECK(status_of(v.port(), get("/data.js", v.host(), std::string("Sec-Fetch-Site: ") + site + "\r\n")) == 200);
  }
}

TEST_CASE("view --serve refuses a taken port, also one taken with SO_REUSEPORT", "[serve][view]") {
  Viewer first("port");
  REQUIRE(first.port() > 0);
  Viewer second("port2", {}, first.port());
  const auto code = second.process().wait_exit(10.0);
  REQUIRE(code.has_value());
  CHECK(*code == 1);
  CHECK_THAT(second.process().read_stderr(),
             Catch::Contains("error: view --serve: cannot listen on 127.0.0.1:" + std::to_string(first.port()) +
                             ": Address already in use (port in use: is another server running? pick another --port)"));
  CHECK(status_of(first.port(), get("/index.html", first.host())) == 200);

  // Another process listening with SO_REUSEPORT: a viewer that set it too would share the port.
  const int s = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  REQUIRE(s >= 0);
  int one = 1;
  REQUIRE(::setsockopt(s, SOL_SOCKET, SO_REUSEPORT, &one, sizeof one) == 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  REQUIRE(::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
  REQUIRE(::listen(s, 4) == 0);
  socklen_t len = sizeof a;
  REQUIRE(::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len) == 0);
  const int taken = ntohs(a.sin_port);
  Viewer third("port3", {}, taken);
  const auto code3 = third.process().wait_exit(10.0);
  ::close(s);
  REQUIRE(code3.has_value());
  CHECK(*code3 == 1);
  CHECK_THAT(third.process().read_stderr(),
             Catch::Contains("cannot listen on 127.0.0.1:" + std::to_string(taken) + ": Address already in use"));
}

TEST_CASE("view --serve limits: header lines and bytes, bodies, other methods, memory stays flat", "[serve][view]") {
  Viewer v("limits");
  REQUIRE(v.port() > 0);
  const int port = v.port();
  const long rss0 = v.process().rss_kib();
  // Other methods: 405 at once, the 128 MiB body never read (the client has not sent it), and
  // the connection closed (after the server's short lingering close).
  const std::vector<std::string> methods = {"POST", "PUT", "DELETE", "PATCH", "OPTIONS", "TRACE", "CONNECT", "BREW"};
  std::vector<std::unique_ptr<TestClient>> clients;
  for (const std::string& method : methods) {
    clients.push_back(std::make_unique<TestClient>(port));
    const std::string req = method + " /data.js HTTP/1.1\r\nHost: " + v.host() + "\r\nContent-Length: 134217728\r\n\r\n";
    REQUIRE(clients.back()->send_all(req.data(), req.size()));
  }
  for (std::size_t i = 0; i < methods.size(); ++i) {
    INFO(methods[i]);
    const auto r = read_response(*clients[i]);
    REQUIRE(r);
    CHECK(r->status == 405);
    CHECK_THAT(r->head, Catch::Contains("Allow: GET, HEAD\r\n"));
    CHECK(r->closed);
  }
  for (auto& c : clients) CHECK(c->closed_by_peer(3.0));
  // A body on GET, by length or chunked: refused, not read.
  CHECK(status_of(port, get("/data.js", v.host(), "Content-Length: 10\r\n")) == 413);
  CHECK(status_of(port, get("/data.js", v.host(), "Transfer-Encoding: chunked\r\n")) == 413);
  CHECK(status_of(port, get("/data.js", v.host(), "Content-Length: 0\r\n")) == 200);
  // Malformed requests.
  for (const std::string& bad : std::vector<std::string>{"GET /data.js\r\n\r\n", "GET  /data.js HTTP/1.1\r\n\r\n", "GET /data.js HTTP/2.0\r\n\r\n",
                                "GET /data.js HTTP/1.1\r\nHost: " + v.host() + "\r\n folded\r\n\r\n",
                                "GET /data.js HTTP/1.1\r\nBad Name: x\r\nHost: " + v.host() + "\r\n\r\n",
                                "GET /data.js HTTP/1.1\r\nnocolon\r\n\r\n"}) {
    INFO(bad);
    CHECK(status_of(port, bad) == 400);
  }
  // 100 lines (request line included) pass, 101 do not; get() writes 4 of them.
  const auto extra_lines = [](int n) {
    std::string s;
    for (int i = 0; i < n; ++i) s += "X-H" + std::to_string(i) + ": y\r\n";
    return s;
  };
  CHECK(status_of(port, get("/index.html", v.host(), extra_lines(96))) == 200);
  CHECK(status_of(port, get("/index.html", v.host(), extra_lines(97))) == 431);
  CHECK(status_of(port, get("/index.html", v.host(), extra_lines(5000))) == 431);
  // 32 KiB of request line and headers pass, one 40 KiB header does not.
  CHECK(status_of(port, get("/index.html", v.host(), "X-Big: " + std::string(30 << 10, 'a') + "\r\n")) == 200);
  CHECK(status_of(port, get("/index.html", v.host(), "X-Big: " + std::string(40 << 10, 'a') + "\r\n")) == 431);
  // 16 MB of header lines, four times, as fast as the server takes them: it closes each
  // connection after its limit (plus what it drains to close cleanly).
  for (int round = 0; round < 4; ++round) {
    TestClient c(port);
    std::string req = "GET /index.html HTTP/1.1\r\nHost: " + v.host() + "\r\n";
    std::string lines;
    for (int i = 0; i < 4096; ++i) lines += "X-Flood: " + std::to_string(i) + "\r\n";
    std::size_t sent = 0;
    const auto deadline = after_s(5.0);
    c.send_all(req.data(), req.size());
    while (sent < (16u << 20) && TestClock::now() < deadline) {
      const long k = c.send_some(lines.data(), lines.size(), 0.5);
      if (k < 0) break;
      sent += static_cast<std::size_t>(k);
    }
    CHECK(sent < (12u << 20));  // what the kernel's socket buffers took, not the server
    CHECK(c.closed_by_peer(3.0));
  }
  // Still serving, and the process no larger than a few MiB over its start.
  CHECK(status_of(port, get("/data.js", v.host())) == 200);
  const long rss1 = v.process().rss_kib();
  INFO("RSS " << rss0 << " KiB before, " << rss1 << " KiB after");
  CHECK(rss1 - rss0 < 8 * 1024);
}

TEST_CASE("view --serve: slow-loris connections do not lock out a new client and are closed at the request timeout",
          "[serve][view]") {
  Viewer v("slow", {"--request-timeout", "1"});
  REQUIRE(v.port() > 0);
  // 12 connections each sending one header line every 100 ms (more than the 8 threads the
  // cpp-httplib server had).
  std::vector<std::unique_ptr<TestClient>> slow;
  for (int i = 0; i < 12; ++i) {
    slow.push_back(std::make_unique<TestClient>(v.port()));
    const std::string start = "GET /data.js HTTP/1.1\r\nHost: " + v.host() + "\r\n";
    REQUIRE(slow.back()->send_all(start.data(), start.size()));
  }
  const auto t0 = TestClock::now();
  bool served = false;
  std::vector<int> status(slow.size(), 0);
  std::vector<double> answered_s(slow.size(), 0.0);
  for (int tick = 0; tick < 25; ++tick) {  // 2.5 s
    for (std::size_t i = 0; i < slow.size(); ++i) {
      if (status[i] != 0) continue;
      if (slow[i]->readable(0)) {  // the server's answer: stop sending
        const auto r = read_response(*slow[i], false, 1.0);
        status[i] = r ? r->status : -1;
        answered_s[i] = std::chrono::duration<double>(TestClock::now() - t0).count();
        continue;
      }
      const std::string line = "X-Slow: " + std::to_string(tick) + "\r\n";
      slow[i]->try_send(line.data(), line.size());
    }
    if (tick == 3) {
      // A new client meanwhile: answered at once.
      const auto start = TestClock::now();
      const auto r = fetch(v.port(), get("/index.html", v.host()));
      served = r && r->status == 200;
      CHECK(std::chrono::duration<double>(TestClock::now() - start).count() < 1.0);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  CHECK(served);
  // Every slow connection got its 408 at about 1 s (the first line was sent just before t0),
  // and is then closed.
  for (std::size_t i = 0; i < slow.size(); ++i) {
    INFO("connection " << i << " answered at " << answered_s[i] << " s");
    CHECK(status[i] == 408);
    CHECK(answered_s[i] < 2.0);
    CHECK(slow[i]->closed_by_peer(3.0));
  }
  // An idle kept-alive connection is closed quietly at the same timeout.
  TestClient idle(v.port());
  const std::string req = get("/index.html", v.host());
  REQUIRE(idle.send_all(req.data(), req.size()));
  REQUIRE(read_response(idle));
  CHECK(idle.closed_by_peer(3.0));
}

TEST_CASE("view --serve: past 32 connections a new one is closed at once, freed slots are reused", "[serve][view]") {
  Viewer v("count", {"--request-timeout", "1"});
  REQUIRE(v.port() > 0);
  std::vector<std::unique_ptr<TestClient>> held;
  for (int i = 0; i < 32; ++i) held.push_back(std::make_unique<TestClient>(v.port()));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // all accepted
  TestClient extra(v.port());
  CHECK(extra.closed_by_peer(2.0));
  // The held ones time out (they never send a request), and the server serves again.
  for (auto& c : held) CHECK(c->closed_by_peer(3.0));
  CHECK(status_of(v.port(), get("/index.html", v.host())) == 200);
}
