// handretarget-loadgen: a bounded loopback load generator for handretarget-predict serve.
//
// N client threads each connect once and run a tight loop like the Unity client: send one
// 16-byte request, read the whole reply, repeat; W warm-up requests, then M timed ones. Prints
// p50/p90/p99/max round trip in microseconds over all clients and the total requests per second.
// Connects only to 127.0.0.1 or ::1, and exits by itself (status 3 past --timeout).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <latch>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <asio.hpp>

#include "common/cli.h"
#include "handretarget/serve/protocol.h"
#include "handretarget/train/trained_model.h"

namespace hr = handretarget;
using asio::ip::tcp;
using Clock = std::chrono::steady_clock;

namespace {

constexpr const char* kUsage = R"(handretarget-loadgen: loopback round-trip load for handretarget-predict serve

usage:
  handretarget-loadgen --port P [--host 127.0.0.1|::1] [--clients N] [--requests M] [--warmup W]
                       [--angles K | --model FILE] [--timeout S]
      N clients (default 1, at most 256), each W warm-up (default 500) then M timed requests
      (default 10000, at most 10,000,000); replies of K floats (default 27, or the model's count).
      Prints p50/p90/p99/max round trip in microseconds and requests per second.
)";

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

void run_client(const tcp::endpoint& ep, int id, long warmup, long requests, int angles, std::latch& ready,
                ClientResult& res) {
  try {
    asio::io_context io;
    tcp::socket s(io);
    asio::error_code ec;
    for (int attempt = 0; attempt < 40; ++attempt) {  // the server may still be starting: ~2 s
      s.connect(ep, ec);
      if (!ec) break;
      s.close();
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    if (ec) throw std::runtime_error("connect: " + ec.message());
    s.set_option(tcp::no_delay(true));
    res.rtt_us.reserve(static_cast<std::size_t>(requests));
    std::vector<std::byte> reply(hr::reply_bytes(angles));
    std::vector<float> values(static_cast<std::size_t>(angles));
    std::byte req[hr::kRequestBytes];
    std::uint32_t rng = 12345u + static_cast<std::uint32_t>(id) * 7919u;
    ready.arrive_and_wait();
    for (long i = 0; i < warmup + requests; ++i) {
      hr::RequestInputs in;
      for (float& v : in) {  // xorshift32 -> [0, 1], as the reference client
        rng ^= rng << 13;
        rng ^= rng >> 17;
        rng ^= rng << 5;
        v = static_cast<float>(rng >> 8) / 16777215.0f;
      }
      hr::encode_request(in, req);
      if (i == warmup) res.start = Clock::now();
      const Clock::time_point t0 = Clock::now();
      asio::write(s, asio::buffer(req, sizeof req));
      asio::read(s, asio::buffer(reply));
      const Clock::time_point t1 = Clock::now();
      if (i >= warmup) res.rtt_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      hr::decode_reply(reply.data(), values);
      for (float v : values) res.nonfinite += std::isfinite(v) ? 0 : 1;
    }
    res.end = Clock::now();
  } catch (const std::exception& e) {
    res.error = e.what();
    ready.count_down(0);
  }
}

int run(int argc, char** argv) {
  hr::cli::Args a(argc, argv, 1, {"host", "port", "clients", "requests", "warmup", "angles", "model", "timeout"}, {},
                  {});
  const std::string host = a.get("host", "127.0.0.1");
  asio::error_code ec;
  const asio::ip::address addr = asio::ip::make_address(host, ec);
  if (ec || !addr.is_loopback()) throw hr::cli::UsageError("--host must be 127.0.0.1 or ::1 (loopback only)");
  const int port = a.number<int>("port", 0);
  if (port < 1 || port > 65535) throw hr::cli::UsageError("--port must be in 1..65535");
  const int clients = a.number<int>("clients", 1);
  const long requests = a.number<long>("requests", 10000);
  const long warmup = a.number<long>("warmup", 500);
  const double timeout_s = a.number<double>("timeout", 120.0);
  if (clients < 1 || clients > 256) throw hr::cli::UsageError("--clients must be in 1..256");
  if (requests < 1 || requests > 10'000'000) throw hr::cli::UsageError("--requests must be in 1..10000000");
  if (warmup < 0 || warmup > 1'000'000) throw hr::cli::UsageError("--warmup must be in 0..1000000");
  int angles = a.number<int>("angles", 27);
  if (a.has("model")) angles = hr::load_trained_model(a.get("model")).layout.n_angles();
  if (angles < 1 || angles > 4096) throw hr::cli::UsageError("--angles must be in 1..4096");
  const tcp::endpoint ep(addr, static_cast<unsigned short>(port));

  std::vector<ClientResult> results(static_cast<std::size_t>(clients));
  std::latch ready(clients);
  std::mutex m;
  std::condition_variable cv;
  int done = 0;
  std::vector<std::thread> threads;
  for (int c = 0; c < clients; ++c) {
    threads.emplace_back([&, c] {
      run_client(ep, c, warmup, requests, angles, ready, results[static_cast<std::size_t>(c)]);
      std::lock_guard<std::mutex> lock(m);
      ++done;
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
  std::printf("loadgen %s port %d: clients %d, %ld requests each after %ld warm-up, %d-float replies\n", host.c_str(),
              port, clients, requests, warmup, angles);
  std::printf("rtt_us p50 %.1f p90 %.1f p99 %.1f max %.1f; %.0f requests/s; non-finite values %ld\n",
              percentile(all, 50), percentile(all, 90), percentile(all, 99), all.back(),
              static_cast<double>(all.size()) / wall, nonfinite);
  return nonfinite == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc > 1 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
      std::fputs(kUsage, stdout);
      return 0;
    }
    return run(argc, argv);
  } catch (const hr::cli::UsageError& e) {
    std::fprintf(stderr, "handretarget-loadgen: %s\n(run handretarget-loadgen --help for usage)\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "handretarget-loadgen: error: %s\n", e.what());
    return 1;
  }
}
