#include "replay.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <optional>
#include <regex>
#include <stdexcept>
#include <thread>
#include <vector>

#include <asio.hpp>

#include "handretarget/data/csv.h"
#include "handretarget/io/output_paths.h"
#include "handretarget/serve/glove_inputs.h"
#include "handretarget/serve/hello.h"
#include "handretarget/serve/protocol.h"
#include "view.h"

namespace handretarget::app {

namespace {

using asio::ip::tcp;
using Clock = std::chrono::steady_clock;

double percentile(std::vector<double> v, double q) {  // nearest rank
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  long i = static_cast<long>(std::ceil(q / 100.0 * static_cast<double>(v.size()))) - 1;
  i = std::clamp(i, 0L, static_cast<long>(v.size()) - 1);
  return v[static_cast<std::size_t>(i)];
}

// Reads exactly n bytes before the deadline (the socket is non-blocking).
void read_exact(tcp::socket& s, std::byte* out, std::size_t n, Clock::time_point deadline, const char* what) {
  while (n > 0) {
    asio::error_code ec;
    const std::size_t k = s.read_some(asio::buffer(out, n), ec);
    if (ec == asio::error::would_block || ec == asio::error::try_again) {
      if (Clock::now() >= deadline) throw std::runtime_error(std::string("no ") + what + " from the server within --timeout");
      s.wait(tcp::socket::wait_read, ec);
      continue;
    }
    if (ec == asio::error::eof) throw std::runtime_error(std::string("the server closed the connection before the ") + what);
    if (ec) throw std::runtime_error(std::string("reading the ") + what + ": " + ec.message());
    out += k;
    n -= k;
  }
}

GloveSide parse_side(const std::string& s) {
  if (s == "left") return GloveSide::kLeft;
  if (s == "right") return GloveSide::kRight;
  return GloveSide::kUnspecified;
}

double wrapped_diff(double a, double b) {
  const double d = std::fmod(std::abs(a - b), 360.0);
  return std::min(d, 360.0 - d);
}

}  // namespace

void define_replay(CLI::App& cmd, ReplayArgs& a) {
  cmd.add_option("--in", a.in, "the glove log (Unity logger CSV: the 4 input columns; TimeStamp if present)")
      ->required()
      ->type_name("LOG.csv");
  cmd.add_option("--out", a.out, "the replies, in the Unity logger's format (TimeStamp, angles, inputs as used)")
      ->required()
      ->type_name("replies.csv");
  cmd.add_option("--port", a.port, "the server's port")->capture_default_str()->transform(cli::in_range(1, 65535));
  cmd.add_option("--host", a.host, "the server's address")->capture_default_str()->type_name("ADDR");
  cmd.add_option("--speed", a.speed, "play X times as fast as the log's timestamps (0.01..1000)")
      ->capture_default_str()
      ->type_name("X")
      ->transform(cli::in_range(0.01, 1000.0));
  cmd.add_option("--side", a.side, "the hand side the hello announces")
      ->capture_default_str()
      ->check(CLI::IsMember({"left", "right", "unspecified"}));
  cmd.add_option("--timeout", a.timeout_s, "seconds to wait for each reply")
      ->capture_default_str()
      ->type_name("S")
      ->transform(cli::in_range(0.001, 86400.0));
  cmd.add_flag("--check", a.check, "compare every reply with csv on the same log and options (needs --model); exit 1 if one differs");
  cmd.add_option("--model", a.model, "with --check: the model file the server serves")->type_name("FILE");
  cmd.add_flag("--allow-incomplete", a.allow_incomplete, "with --check: use a model whose training did not finish");
  cmd.add_option_function<std::string>(
         "--smooth", [&a](const std::string& s) { a.filters.one_euro = parse_one_euro(s, "--smooth"); a.filters.smooth = true; },
         "ask the server to smooth this connection (One Euro MIN_CUTOFF,BETA) on the log's times")
      ->type_name("MIN_CUTOFF,BETA");
  cmd.add_flag("--mirror", a.filters.mirror, "ask the server to mirror this connection's replies");
}

int run_replay(const ReplayArgs& a, const std::function<Predictor(const std::string& path)>& load) {
  if (a.check && a.model.empty()) throw cli::UsageError("--check needs --model: the model file the server serves");
  if (!a.check && !a.model.empty()) throw cli::UsageError("--model is only used with --check");
  std::vector<PathArg> inputs = {{"--in", a.in}};
  if (!a.model.empty()) inputs.push_back({"--model", a.model});
  require_distinct_outputs(inputs, {{"--out", a.out}});
  check_output_file({"--out", a.out});
  GloveInputs g = read_glove_inputs(a.in);
  const long n = g.rows();
  std::vector<double> times(static_cast<std::size_t>(n));
  for (long r = 0; r < n; ++r) {
    times[static_cast<std::size_t>(r)] = g.timestamps.empty() ? static_cast<double>(r) * kDefaultFrameIntervalS
                                                              : g.timestamps[static_cast<std::size_t>(r)];
  }
  std::optional<Predictor> predictor;
  if (a.check) predictor.emplace(load(a.model));

  asio::io_context io;
  tcp::socket sock(io);
  asio::error_code ec;
  const asio::ip::address addr = asio::ip::make_address(a.host == "localhost" ? "127.0.0.1" : a.host, ec);
  if (ec) throw cli::UsageError("--host " + a.host + " is not an IP address (e.g. 127.0.0.1)");
  sock.connect(tcp::endpoint(addr, static_cast<unsigned short>(a.port)), ec);
  if (ec) throw std::runtime_error("cannot connect to " + a.host + " port " + std::to_string(a.port) + ": " + ec.message());
  sock.set_option(tcp::no_delay(true));
  sock.non_blocking(true);

  HelloOptions o;
  o.side = parse_side(a.side);
  o.mirror = a.filters.mirror;
  o.smooth = a.filters.smooth;
  if (o.smooth) {
    o.min_cutoff_hz = a.filters.one_euro.min_cutoff_hz;
    o.beta = a.filters.one_euro.beta;
  }
  // The log's times travel with each frame, so the server smooths on them whatever the network
  // does, as csv does on the TimeStamp column: the replies are comparable row for row.
  o.timestamps = true;
  const auto hello = encode_hello(o);
  asio::write(sock, asio::buffer(hello), ec);
  if (ec) throw std::runtime_error("sending the hello: " + ec.message());
  const auto deadline = [&] {
    return Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(a.timeout_s));
  };
  std::vector<std::byte> head(kServerHelloFixedBytes);
  read_exact(sock, head.data(), head.size(), deadline(), "hello reply");
  const std::size_t size = server_hello_size(head);
  if (size == 0) {
    throw std::runtime_error("the server at " + a.host + " port " + std::to_string(a.port) +
                             " does not speak protocol v2 (its reply is not a server hello); replay needs a v2 server");
  }
  head.resize(size);
  read_exact(sock, head.data() + kServerHelloFixedBytes, size - kServerHelloFixedBytes, deadline(), "hello reply");
  const ServerHello sh = decode_server_hello(head);
  if (!sh.accepted) throw std::runtime_error("the server refused the hello: " + sh.text);
  const int n_angles = sh.n_angles;
  if (predictor && predictor->n_angles() != n_angles) {
    throw std::runtime_error("--model " + a.model + " has " + std::to_string(predictor->n_angles()) +
                             " angles, the server replies " + std::to_string(n_angles) + ": not the model it serves");
  }

  Eigen::MatrixXd replies(n, n_angles);
  std::vector<double> latency_us, timing_us;
  latency_us.reserve(static_cast<std::size_t>(n));
  timing_us.reserve(static_cast<std::size_t>(n));
  std::uint64_t status_counts[4] = {0, 0, 0, 0};
  std::vector<std::byte> req(kTimedRequestBytes), rep(v2_reply_bytes(n_angles));
  std::vector<float> angles(static_cast<std::size_t>(n_angles));
  const Clock::time_point start = Clock::now();
  for (long r = 0; r < n; ++r) {
    const double offset = (times[static_cast<std::size_t>(r)] - times[0]) / a.speed;
    const Clock::time_point due = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(offset));
    std::this_thread::sleep_until(due);
    const RequestInputs in{static_cast<float>(g.inputs(r, 0)), static_cast<float>(g.inputs(r, 1)),
                           static_cast<float>(g.inputs(r, 2)), static_cast<float>(g.inputs(r, 3))};
    encode_v2_request(in, true, times[static_cast<std::size_t>(r)], req.data());
    const Clock::time_point sent = Clock::now();
    asio::write(sock, asio::buffer(req), ec);
    if (ec) throw std::runtime_error("sending row " + std::to_string(g.lines[static_cast<std::size_t>(r)]) + ": " + ec.message());
    read_exact(sock, rep.data(), rep.size(), deadline(), "reply");
    const Clock::time_point got = Clock::now();
    latency_us.push_back(std::chrono::duration<double, std::micro>(got - sent).count());
    timing_us.push_back(std::chrono::duration<double, std::micro>(sent - due).count());
    const auto status = std::to_integer<std::uint8_t>(rep[0]);
    for (int b = 0; b < 4; ++b) {
      if (status & (1u << b)) ++status_counts[b];
    }
    decode_reply(rep.data() + kReplyHeaderBytes, angles);
    for (int i = 0; i < n_angles; ++i) replies(r, i) = angles[static_cast<std::size_t>(i)];
  }
  const double wall = std::chrono::duration<double>(Clock::now() - start).count();

  // The inputs as the server used them (its input policy), as csv writes them.
  Recording rec;
  rec.source = a.out;
  // The layout the server named in its summary ("27 angles (TIM)"), else the model's.
  if (predictor) {
    rec.layout = predictor->layout();
  } else {
    std::smatch m;
    static const std::regex letters_re(R"(\(([TIMRP]+)\))");
    if (!std::regex_search(sh.text, m, letters_re)) throw std::runtime_error("the server's summary names no layout: " + sh.text);
    rec.layout = HandLayout::from_letters(m[1]);
  }
  if (rec.layout.n_angles() != n_angles) throw std::runtime_error("the server's layout does not match its angle count: " + sh.text);
  InputSanitizer sanitizer;
  Eigen::MatrixXd used = g.inputs;
  for (Eigen::Index r = 0; r < used.rows(); ++r) {
    RequestInputs x;
    for (int i = 0; i < 4; ++i) x[static_cast<std::size_t>(i)] = static_cast<float>(used(r, i));
    sanitizer.apply(x);
    for (int i = 0; i < 4; ++i) used(r, i) = x[static_cast<std::size_t>(i)];
  }
  rec.inputs = used;
  rec.angles = replies;
  rec.timestamps = g.timestamps;
  write_recording(a.out, rec);

  std::printf("replayed %ld rows of %s to %s port %d at speed %g in %.3f s (%s); wrote %s\n", n, a.in.c_str(),
              a.host.c_str(), a.port, a.speed, wall, sh.text.c_str(), a.out.c_str());
  std::printf("latency_us p50 %.1f p99 %.1f max %.1f; send time after the log's time, us: p50 %.1f p99 %.1f max %.1f\n",
              percentile(latency_us, 50), percentile(latency_us, 99), percentile(latency_us, 100),
              percentile(timing_us, 50), percentile(timing_us, 99), percentile(timing_us, 100));
  std::printf("status: clamped %llu, not finite %llu, model unfinished %llu, reply held %llu\n",
              static_cast<unsigned long long>(status_counts[0]), static_cast<unsigned long long>(status_counts[1]),
              static_cast<unsigned long long>(status_counts[2]), static_cast<unsigned long long>(status_counts[3]));
  if (!predictor) return 0;
  InputSanitizer csv_sanitizer;
  Eigen::MatrixXd csv_inputs = g.inputs;
  const Eigen::MatrixXd want = predict_glove_stream(*predictor, csv_inputs, csv_sanitizer, a.filters, g.timestamps);
  double worst = 0.0;
  long worst_row = 0;
  int worst_angle = 0;
  for (long r = 0; r < n; ++r) {
    for (int i = 0; i < n_angles; ++i) {
      const double d = wrapped_diff(replies(r, i), want(r, i));
      if (d > worst) {
        worst = d;
        worst_row = r;
        worst_angle = i;
      }
    }
  }
  // The server and csv run the same float path on the same times: any difference is a bug.
  constexpr double kCheckToleranceDeg = 1e-4;
  if (worst > kCheckToleranceDeg) {
    std::printf("check: FAILED: line %ld, %s: the server replied %.6f, csv gives %.6f (%.3g deg apart; tolerance %g)\n",
                g.lines[static_cast<std::size_t>(worst_row)], rec.layout.angle_column(worst_angle).c_str(),
                replies(worst_row, worst_angle), want(worst_row, worst_angle), worst, kCheckToleranceDeg);
    return 1;
  }
  std::printf("check: every reply equals csv on the same log (largest difference %.3g deg over %ld rows)\n", worst, n);
  return 0;
}

}  // namespace handretarget::app
