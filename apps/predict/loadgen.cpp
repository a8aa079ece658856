// handretarget-loadgen: a bounded loopback load generator for handretarget-predict serve.
//
// N clients each connect once and run a tight loop like the Unity client: send one 16-byte
// request, read the whole reply, repeat; W warm-up requests, then M timed ones. Prints
// p50/p90/p99/max round trip in microseconds over all clients and the total requests per second.
// By default each client is its own thread with blocking calls (what a Unity client does).
// --threads T < N runs the N connections on T event-loop threads instead (one request in flight
// per connection, as wrk does): on a small machine 16 blocking client threads spend more CPU on
// wake-ups than the server under test, and that is what their p99 then measures.
// --v2: each connection begins with a protocol v2 hello (no options) and reads v2 replies
// (a status byte, 3 zero bytes, the angles), to compare the two protocols' round trips.
// Connects only to 127.0.0.1 or ::1, and exits by itself (status 3 past --timeout).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <latch>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <asio.hpp>

#include "common/cli.h"
#include "handretarget/serve/hello.h"
#include "handretarget/serve/protocol.h"
#include "handretarget/io/trained_model.h"

namespace hr = handretarget;
using asio::ip::tcp;
using Clock = std::chrono::steady_clock;

namespace {

struct LoadgenArgs {
  std::string host = "127.0.0.1";
  int port = 0;
  int clients = 1;
  int threads = 0;  // 0: one per client
  long requests = 10000;
  long warmup = 500;
  int angles = 27;
  std::string model;
  double timeout_s = 120.0;
  bool spin = false;
  bool v2 = false;
};

// Set once before the clients start: v2 replies have a header before the angles.
bool g_v2 = false;
std::size_t reply_size(int angles) { return g_v2 ? hr::v2_reply_bytes(angles) : hr::reply_bytes(angles); }
std::size_t angles_offset() { return g_v2 ? hr::kReplyHeaderBytes : 0; }

struct ClientResult {
  std::vector<double> rtt_us;
  Clock::time_point start, end;
  long nonfinite = 0;
  std::string error;
};

double percentile(const std::vector<double>& sorted, double q) {  // nearest rank
  if (sorted.empty()) return 0.0;
  long i = static_cast<long>(std::ceil(q / 100.0 * static_cast<double>(sorted.size()))) - 1;
  i = std::clamp(i, 0L, static_cast<long>(sorted.size()) - 1);
  return sorted[static_cast<std::size_t>(i)];
}

void connect_with_retry(tcp::socket& s, const tcp::endpoint& ep) {
  asio::error_code ec;
  for (int attempt = 0; attempt < 40; ++attempt) {  // the server may still be starting: ~2 s
    s.connect(ep, ec);
    if (!ec) break;
    s.close();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (ec) throw std::runtime_error("connect: " + ec.message());
  s.set_option(tcp::no_delay(true));
  if (!g_v2) return;
  const auto hello = hr::encode_hello(hr::HelloOptions{});
  asio::write(s, asio::buffer(hello));
  std::vector<std::byte> head(hr::kServerHelloFixedBytes);
  asio::read(s, asio::buffer(head));
  const std::size_t n = hr::server_hello_size(head);
  if (n == 0) throw std::runtime_error("--v2: the server's reply to the hello is not a server hello (a v1-only server?)");
  head.resize(n);
  asio::read(s, asio::buffer(head.data() + hr::kServerHelloFixedBytes, n - hr::kServerHelloFixedBytes));
  const hr::ServerHello h = hr::decode_server_hello(head);
  if (!h.accepted) throw std::runtime_error("--v2: the server refused the hello: " + h.text);
}

void next_request(std::uint32_t& rng, std::byte* req) {
  hr::RequestInputs in;
  for (float& v : in) {  // xorshift32 -> [0, 1], as the reference client
    rng ^= rng << 13;
    rng ^= rng >> 17;
    rng ^= rng << 5;
    v = static_cast<float>(rng >> 8) / 16777215.0f;
  }
  hr::encode_request(in, req);
}

void run_client(const tcp::endpoint& ep, int id, long warmup, long requests, int angles, std::latch& ready,
                ClientResult& res) {
  try {
    asio::io_context io;
    tcp::socket s(io);
    connect_with_retry(s, ep);
    res.rtt_us.reserve(static_cast<std::size_t>(requests));
    std::vector<std::byte> reply(reply_size(angles));
    std::vector<float> values(static_cast<std::size_t>(angles));
    std::byte req[hr::kRequestBytes];
    std::uint32_t rng = 12345u + static_cast<std::uint32_t>(id) * 7919u;
    ready.arrive_and_wait();
    for (long i = 0; i < warmup + requests; ++i) {
      next_request(rng, req);
      if (i == warmup) res.start = Clock::now();
      const Clock::time_point t0 = Clock::now();
      asio::write(s, asio::buffer(req, sizeof req));
      asio::read(s, asio::buffer(reply));
      const Clock::time_point t1 = Clock::now();
      if (i >= warmup) res.rtt_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      hr::decode_reply(reply.data() + angles_offset(), values);
      for (float v : values) res.nonfinite += std::isfinite(v) ? 0 : 1;
    }
    res.end = Clock::now();
  } catch (const std::exception& e) {
    res.error = e.what();
    ready.count_down(0);
  }
}

// One event-loop thread driving several connections, each with one request in flight.
class LoopClient {
 public:
  LoopClient(asio::io_context& io, int id, long warmup, long requests, int angles, ClientResult& res)
      : s_(io), warmup_(warmup), requests_(requests), reply_(reply_size(angles)),
        values_(static_cast<std::size_t>(angles)), rng_(12345u + static_cast<std::uint32_t>(id) * 7919u), res_(res) {
    res_.rtt_us.reserve(static_cast<std::size_t>(requests));
  }
  tcp::socket& socket() { return s_; }
  void send() {
    if (i_ == warmup_ + requests_) {
      res_.end = Clock::now();
      return;
    }
    next_request(rng_, req_);
    if (i_ == warmup_) res_.start = Clock::now();
    t0_ = Clock::now();
    asio::async_write(s_, asio::buffer(req_, sizeof req_), [this](const asio::error_code& ec, std::size_t) {
      if (ec) return fail(ec);
      asio::async_read(s_, asio::buffer(reply_), [this](const asio::error_code& e, std::size_t) {
        if (e) return fail(e);
        const Clock::time_point t1 = Clock::now();
        if (i_ >= warmup_) res_.rtt_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0_).count());
        hr::decode_reply(reply_.data() + angles_offset(), values_);
        for (float v : values_) res_.nonfinite += std::isfinite(v) ? 0 : 1;
        ++i_;
        send();
      });
    });
  }

 private:
  void fail(const asio::error_code& ec) { res_.error = "request " + std::to_string(i_) + ": " + ec.message(); }
  tcp::socket s_;
  long warmup_, requests_, i_ = 0;
  std::vector<std::byte> reply_;
  std::vector<float> values_;
  std::byte req_[hr::kRequestBytes];
  std::uint32_t rng_;
  Clock::time_point t0_;
  ClientResult& res_;
};

void run_loop(const tcp::endpoint& ep, const std::vector<int>& ids, long warmup, long requests, int angles, bool spin,
              std::latch& ready, std::vector<ClientResult>& results) {
  try {
    asio::io_context io(1);
    std::vector<std::unique_ptr<LoopClient>> clients;
    for (int id : ids) {
      clients.push_back(std::make_unique<LoopClient>(io, id, warmup, requests, angles,
                                                     results[static_cast<std::size_t>(id)]));
      connect_with_retry(clients.back()->socket(), ep);
    }
    ready.arrive_and_wait();
    for (auto& c : clients) c->send();
    if (spin) {
      while (!io.stopped()) io.poll();  // never sleeps: the server's send then wakes nobody
    } else {
      io.run();
    }
  } catch (const std::exception& e) {
    for (int id : ids) results[static_cast<std::size_t>(id)].error = e.what();
    ready.count_down(0);
  }
}

int run(const LoadgenArgs& a) {
  const std::string& host = a.host;
  asio::error_code ec;
  const asio::ip::address addr = asio::ip::make_address(host, ec);
  if (ec || !addr.is_loopback()) throw hr::cli::UsageError("--host must be 127.0.0.1 or ::1 (loopback only)");
  const int port = a.port;
  const int clients = a.clients;
  const long requests = a.requests;
  const long warmup = a.warmup;
  const double timeout_s = a.timeout_s;
  const int nthreads = a.threads > 0 ? a.threads : clients;
  const bool spin = a.spin;
  if (spin && nthreads == clients) throw hr::cli::UsageError("--spin needs --threads below --clients (event loops)");
  if (nthreads > clients) throw hr::cli::UsageError("--threads must be in 1..clients");
  const int angles = a.model.empty() ? a.angles : hr::load_trained_model(a.model).layout.n_angles();
  g_v2 = a.v2;
  const tcp::endpoint ep(addr, static_cast<unsigned short>(port));

  std::vector<ClientResult> results(static_cast<std::size_t>(clients));
  std::latch ready(nthreads);
  std::mutex m;
  std::condition_variable cv;
  int done = 0;
  std::vector<std::thread> threads;
  for (int t = 0; t < nthreads; ++t) {
    threads.emplace_back([&, t] {
      std::vector<int> ids;  // this thread's clients
      for (int c = t; c < clients; c += nthreads) ids.push_back(c);
      if (nthreads == clients) {
        run_client(ep, t, warmup, requests, angles, ready, results[static_cast<std::size_t>(t)]);
      } else {
        run_loop(ep, ids, warmup, requests, angles, spin, ready, results);
      }
      std::lock_guard<std::mutex> lock(m);
      done += static_cast<int>(ids.size());
      cv.notify_one();
    });
  }
  {
    std::unique_lock<std::mutex> lock(m);
    const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
    if (!cv.wait_until(lock, deadline, [&] { return done == clients; })) {
      std::fprintf(stderr, "handretarget-loadgen: timed out after %g s (%d of %d clients done)\n", timeout_s, done,
                   clients);
      std::fflush(stderr);
      std::_Exit(3);  // clients blocked in recv: do not wait for them
    }
  }
  for (auto& t : threads) t.join();

  std::vector<double> all;
  Clock::time_point first = Clock::time_point::max(), last = Clock::time_point::min();
  long nonfinite = 0;
  for (const auto& r : results) {
    if (!r.error.empty()) throw std::runtime_error("client failed: " + r.error);
    all.insert(all.end(), r.rtt_us.begin(), r.rtt_us.end());
    first = std::min(first, r.start);
    last = std::max(last, r.end);
    nonfinite += r.nonfinite;
  }
  std::sort(all.begin(), all.end());
  const double wall = std::chrono::duration<double>(last - first).count();
  std::printf("loadgen %s port %d: clients %d on %d %s, %ld requests each after %ld warm-up, %d-float replies, protocol %s\n",
              host.c_str(), port, clients, nthreads, nthreads == clients ? "blocking threads" : "event-loop threads",
              requests, warmup, angles, a.v2 ? "v2" : "v1");
  std::printf("rtt_us p50 %.1f p90 %.1f p99 %.1f max %.1f; %.0f requests/s; non-finite values %ld\n",
              percentile(all, 50), percentile(all, 90), percentile(all, 99), all.back(),
              static_cast<double>(all.size()) / wall, nonfinite);
  return nonfinite == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app(
      "handretarget-loadgen: loopback round-trip load for handretarget-predict serve. N clients each run W warm-up "
      "then M timed requests (replies of K floats, or the model's count) and it prints p50/p90/p99/max round trip in "
      "microseconds and requests per second.",
      "handretarget-loadgen");
  LoadgenArgs a;
  app.add_option("--port", a.port, "the server's port")->required()->transform(hr::cli::in_range(1, 65535));
  app.add_option("--host", a.host, "127.0.0.1 or ::1 (loopback only)")->capture_default_str();
  app.add_option("--clients", a.clients, "clients, each on its own connection")
      ->capture_default_str()
      ->transform(hr::cli::in_range(1, 256));
  app.add_option("--requests", a.requests, "timed requests per client")
      ->capture_default_str()
      ->transform(hr::cli::in_range(1L, 10'000'000L));
  app.add_option("--warmup", a.warmup, "warm-up requests per client")
      ->capture_default_str()
      ->transform(hr::cli::in_range(0L, 1'000'000L));
  app.add_option("--threads", a.threads,
                 "threads (default: one blocking thread per client; fewer: event loops, clients shared round-robin)")
      ->type_name("T")
      ->transform(hr::cli::in_range(1, 256));
  app.add_flag("--spin", a.spin, "event loops poll without sleeping (measures the server alone; needs --threads)");
  app.add_option("--angles", a.angles, "floats per reply")
      ->capture_default_str()
      ->transform(hr::cli::in_range(1, 4096));
  app.add_option("--model", a.model, "take the reply size from this model file")->type_name("FILE");
  app.add_flag("--v2", a.v2, "begin each connection with a protocol v2 hello (no options) and read v2 replies");
  app.add_option("--timeout", a.timeout_s, "give up after this many seconds (exit 3)")
      ->capture_default_str()
      ->type_name("S")
      ->transform(hr::cli::in_range(0.001, 86400.0));
  return hr::cli::run_main(app, argc, argv, [&] { return run(a); });
}
