#include "server.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <cstdlib>
#include <memory>
#include <new>
#include <stdexcept>
#include <vector>

#include <asio.hpp>

#include "handretarget/core/quote.h"

#include "handretarget/core/errors.h"
#include "handretarget/core/file_io.h"
#include "handretarget/core/paths.h"

#include "platform.h"
#include "recorder.h"

namespace handretarget::app {

namespace {

using asio::ip::tcp;
using Clock = std::chrono::steady_clock;

// Only for values validate() has bounded (<= kMaxTimeoutS): beyond ~9.2e9 s the cast to int64
// nanoseconds overflows, which is how --idle-timeout 1e12 used to close everything at once.
Clock::duration seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

void check_range(const char* flag, double value, double max, const char* unit, const char* zero) {
  // Written so that NaN fails too.
  if (!(value >= 0.0 && value <= max)) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "%s %g is out of range: it must be %s in 0..%g%s", flag, value, unit, max, zero);
    throw std::invalid_argument(buf);
  }
}

class Server;

// One client. Lives in a shared_ptr held by the server's slot table and by the one pending
// asio operation, so a handler that runs after close() still finds valid memory.
class Connection : public std::enable_shared_from_this<Connection> {
 public:
  Connection(Server& server, tcp::socket socket, const Predictor& predictor, std::size_t backlog, int slot,
             std::uint64_t ordinal);
  void start();
  void close(std::uint64_t ServerStats::*reason);
  // SIGINT/SIGTERM: stop reading, answer the whole frames already received, then close.
  void drain();
  // Called by the server's sweep timer.
  void check_timeouts(Clock::time_point now, const ServerOptions& o);
  bool closed() const { return closed_; }
  // True if no complete request arrived within kEvictionGraceS (a fresh connection that has sent
  // none yet counts as without one): such a connection may be replaced when every slot is taken.
  bool replaceable(Clock::time_point now) const {
    return !completed_any_ || now - last_request_ >= seconds(kEvictionGraceS);
  }
  Clock::time_point last_request() const { return last_request_; }
  // --record: hands the buffered rows to the OS (the sweep timer calls it every 0.25 s at most).
  void flush_recording();

 private:
  void pump();
  // The connection's first bytes: a hello (v2) or not (v1). False while they cannot tell yet.
  bool decide_protocol();
  // A bad hello: the server's refusal naming the field, then close once it is sent.
  void refuse(const HelloParse& why);
  // One v2 request frame -> its reply at out_end_.
  void answer_v2(const std::byte* frame);
  bool room_for_reply() const { return out_free() >= reply_size_ + kMessageRoom; }
  void flush();
  void start_read();
  void on_received(std::size_t n);
  std::size_t out_free() const { return out_.size() - out_end_; }
  void compact_out();
  void start_recording(int version);
  void record(const RequestInputs& raw, double sender_s, int status);
  // out_ keeps this much beyond the reply backlog for one server message (hello reply or error).
  static constexpr std::size_t kMessageRoom = kServerHelloFixedBytes + kMaxServerTextBytes;
  enum class Protocol { kUndecided, kV1, kV2 };

  Server& server_;
  tcp::socket socket_;
  Predictor::Stream stream_;
  FrameAssembler assembler_;
  InputSanitizer sanitizer_;
  std::vector<float> angles_;
  std::vector<std::byte> out_;   // unsent replies in [out_begin_, out_end_)
  std::size_t out_begin_ = 0;
  std::size_t out_end_ = 0;
  std::size_t reply_bytes_;
  std::size_t reply_size_;  // reply_bytes_ (v1) or v2_reply_bytes
  Protocol protocol_ = Protocol::kUndecided;
  HelloOptions hello_;
  std::uint64_t frames_ = 0;     // request frames answered
  double last_sender_time_ = 0;  // v2 with timestamps: the last finite sender time
  std::uint64_t ordinal_;         // this connection's number since the server started (1, 2, ...)
  std::chrono::system_clock::time_point accepted_wall_;
  Clock::time_point accepted_;
  std::unique_ptr<SessionRecorder> recorder_;
  int slot_;
  bool completed_any_ = false;
  bool reading_ = false;
  bool writing_ = false;
  bool draining_ = false;
  bool closing_ = false;  // a refusal is queued: send it, read nothing more, close
  bool closed_ = false;
  // Activity is counted in whole requests, not bytes, so a client dribbling a byte at a time
  // is not active (slow-loris): the idle timeout runs from the last complete request (or the
  // connect), the frame timeout from the read that started the incomplete frame.
  Clock::time_point last_request_;
  Clock::time_point frame_started_;
  Clock::time_point last_send_progress_;
};

class Server {
 public:
  Server(const Predictor& predictor, const ServerOptions& options)
      : predictor_(predictor),
        options_(options),
        io_(platform::io_concurrency_hint()),
        acceptor_(io_),
        // Before the ready line: a stop request from then on drains instead of killing.
        stop_requests_(io_, [this](int sig) { on_stop_request(sig); }),
        sweep_(io_),
        slots_(static_cast<std::size_t>(std::max(options.max_clients, 0))) {}

  std::string listen() {
    asio::error_code ec;
    std::string host = options_.host == "localhost" ? "127.0.0.1" : options_.host;
    const asio::ip::address addr = asio::ip::make_address(host, ec);
    if (ec) throw std::runtime_error("--host " + quote_excerpt(options_.host) + " is not an IP address (e.g. 127.0.0.1 or ::1)");
    if (!addr.is_loopback() && !options_.allow_remote) {
      throw std::runtime_error("--host " + options_.host +
                               " is not a loopback address; the protocol has no authentication, so "
                               "binding it needs --allow-remote");
    }
    const tcp::endpoint ep(addr, options_.port);
    const std::string where = host + ":" + std::to_string(options_.port);
    acceptor_.open(ep.protocol(), ec);
    if (ec) throw std::runtime_error("cannot open a socket for " + where + ": " + platform::error_text(ec));
    platform::claim_port(acceptor_, ec);
    if (ec) throw std::runtime_error("cannot open a socket for " + where + ": " + platform::error_text(ec));
    acceptor_.bind(ep, ec);
    if (ec) {
      std::string hint = ec == asio::error::address_in_use ? " (port in use: is another server running? pick another --port)" : "";
      throw std::runtime_error("cannot listen on " + where + ": " + platform::error_text(ec) + hint);
    }
    acceptor_.listen(asio::socket_base::max_listen_connections, ec);
    if (ec) {
      throw std::runtime_error("cannot listen on " + where + ": " + platform::error_text(ec));
    }
    // DescriptorReserve::shed() calls accept() itself and must never block.
    acceptor_.non_blocking(true, ec);
    if (ec) throw std::runtime_error("cannot listen on " + where + ": " + platform::error_text(ec));
    const tcp::endpoint bound = acceptor_.local_endpoint(ec);
    return host + " port " + std::to_string(bound.port());
  }

  ServerStats run() {
    accept();
    arm_sweep();
    if (options_.busy_poll_us <= 0) {
      io_.run();
      return stats_;
    }
    // run() with a bounded spin: poll() runs every ready handler without blocking; only after
    // busy_poll_us without any does run_one() sleep in epoll. Both return once the context is
    // out of work (the same end as run()).
    const Clock::duration spin = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double, std::micro>(options_.busy_poll_us));
    Clock::time_point last_work = Clock::now();
    while (!io_.stopped()) {
      if (io_.poll() > 0) {
        last_work = Clock::now();
      } else if (Clock::now() - last_work >= spin) {
        io_.run_one();
        last_work = Clock::now();
      }
    }
    return stats_;
  }

  const Predictor& predictor() const { return predictor_; }
  const ServerOptions& options() const { return options_; }
  ServerStats& stats() { return stats_; }
  void release(int slot) {
    slots_[static_cast<std::size_t>(slot)].reset();
    --active_;
  }

 private:
  void accept() {
    acceptor_.async_accept([this](const asio::error_code& ec, tcp::socket socket) {
      if (stopping_) return;
      if (ec) {
        const bool out_of_fds = platform::DescriptorReserve::out_of_descriptors(ec);
        if (out_of_fds && shed_at_fd_limit()) {
          accept();
          return;
        }
        // Nothing could be shed (or another error): retry shortly instead of spinning on a
        // failing accept.
        if (!out_of_fds) ++stats_.errors;
        accept_retry_ = std::make_unique<asio::steady_timer>(io_, std::chrono::milliseconds(100));
        accept_retry_->async_wait([this](const asio::error_code& e) { if (!e && !stopping_) accept(); });
        return;
      }
      on_accept(std::move(socket));
      accept();
    });
  }

  // Out of descriptors, the pending connections would wait unanswered in the listen queue (the
  // client sees a connected socket and no reply): close them at once (platform.h). Returns false
  // if nothing could be accepted.
  bool shed_at_fd_limit() {
    const std::uint64_t shed = reserve_.shed(acceptor_);
    stats_.fd_limit += shed;
    return shed > 0;
  }

  // Every slot taken: the connection that has gone longest without a complete request, if it is
  // outside its grace, or slots_.end(). O(max_clients), on the accept path only.
  std::vector<std::shared_ptr<Connection>>::iterator replaceable_slot() {
    const Clock::time_point now = Clock::now();
    auto victim = slots_.end();
    for (auto it = slots_.begin(); it != slots_.end(); ++it) {
      if (!*it || !(*it)->replaceable(now)) continue;
      if (victim == slots_.end() || (*it)->last_request() < (*victim)->last_request()) victim = it;
    }
    return victim;
  }

  void on_accept(tcp::socket socket) {
    auto free_slot = std::find(slots_.begin(), slots_.end(), nullptr);
    if (free_slot == slots_.end()) {
      // Without this, connections that hold a slot and complete no requests (slow-loris, a
      // client that connected and went away) lock out everyone else until they time out.
      free_slot = replaceable_slot();
      if (free_slot != slots_.end()) {
        auto victim = *free_slot;  // close() releases the slot
        victim->close(&ServerStats::evicted);
      }
    }
    if (free_slot == slots_.end()) {
      // The protocol has no error frame: closing is the message (Redis sends an error first).
      ++stats_.rejected;
      asio::error_code ignored;
      socket.close(ignored);
      return;
    }
    const int slot = static_cast<int>(free_slot - slots_.begin());
    try {
      auto c = std::make_shared<Connection>(*this, std::move(socket), predictor_, options_.max_backlog_bytes, slot,
                                            stats_.accepted + 1);
      *free_slot = c;
      ++active_;
      ++stats_.accepted;
      c->start();
    } catch (const std::exception&) {
      ++stats_.errors;  // out of memory or a socket option failing: drop this client only
    }
  }

  void on_stop_request(int sig) {
    if (stopping_) {
      std::fprintf(stderr, "handretarget-predict: second signal (%d): exiting now\n", sig);
      std::fflush(stderr);
      std::_Exit(2);
    }
    stopping_ = true;
    drain_deadline_ = Clock::now() + seconds(options_.drain_timeout_s);
    asio::error_code ignored;
    acceptor_.close(ignored);
    if (accept_retry_) accept_retry_->cancel();
    for (auto& c : slots_) {
      if (!c) continue;
      auto keep = c;  // drain() may close the connection and release its slot
      keep->drain();
    }
    finish_if_done();
  }

  void finish_if_done() {
    if (stopping_ && active_ == 0) {
      sweep_.cancel();
      stop_requests_.cancel();
    }
  }

  // One timer for all connections: per-request timer resets would cost a syscall-free but
  // queue-touching cancel/rearm every frame; a coarse sweep costs nothing on the request path.
  void arm_sweep() {
    double tick = 0.25;
    if (options_.idle_timeout_s > 0) tick = std::min(tick, options_.idle_timeout_s / 4);
    if (options_.send_timeout_s > 0) tick = std::min(tick, options_.send_timeout_s / 4);
    if (options_.frame_timeout_s > 0) tick = std::min(tick, options_.frame_timeout_s / 4);
    tick = std::max(tick, 0.005);
    sweep_.expires_after(seconds(stopping_ ? 0.02 : tick));
    sweep_.async_wait([this](const asio::error_code& ec) {
      if (ec) return;
      const Clock::time_point now = Clock::now();
      for (auto& c : slots_) {
        if (!c) continue;
        auto keep = c;  // check_timeouts may release the slot
        keep->flush_recording();
        if (stopping_ && now >= drain_deadline_) {
          keep->close(&ServerStats::send_timeouts);
        } else {
          keep->check_timeouts(now, options_);
        }
      }
      finish_if_done();
      if (!(stopping_ && active_ == 0)) arm_sweep();
    });
  }

  const Predictor& predictor_;
  ServerOptions options_;
  asio::io_context io_;
  tcp::acceptor acceptor_;
  platform::StopRequests stop_requests_;
  asio::steady_timer sweep_;
  std::unique_ptr<asio::steady_timer> accept_retry_;
  platform::DescriptorReserve reserve_;
  std::vector<std::shared_ptr<Connection>> slots_;
  int active_ = 0;
  bool stopping_ = false;
  Clock::time_point drain_deadline_;
  ServerStats stats_;
};

Connection::Connection(Server& server, tcp::socket socket, const Predictor& predictor, std::size_t backlog,
                       int slot, std::uint64_t ordinal)
    : server_(server),
      socket_(std::move(socket)),
      stream_(predictor, server.options().filters),
      angles_(static_cast<std::size_t>(predictor.n_angles())),
      out_(std::max(backlog, v2_reply_bytes(predictor.n_angles())) + kMessageRoom),
      reply_bytes_(reply_bytes(predictor.n_angles())),
      reply_size_(reply_bytes_),
      ordinal_(ordinal),
      accepted_wall_(std::chrono::system_clock::now()),
      accepted_(Clock::now()),
      slot_(slot),
      last_request_(Clock::now()),
      frame_started_(last_request_),
      last_send_progress_(last_request_) {
  socket_.set_option(tcp::no_delay(true));
  socket_.non_blocking(true);
}

void Connection::start() { pump(); }

void Connection::close(std::uint64_t ServerStats::*reason) {
  if (closed_) return;
  closed_ = true;
  flush_recording();
  recorder_.reset();
  if (reason) ++(server_.stats().*reason);
  server_.stats().inputs += sanitizer_.counts();
  asio::error_code ignored;
  socket_.close(ignored);  // pending operations complete with operation_aborted
  server_.release(slot_);  // may drop the last owner but one: a pending handler's copy
}

void Connection::drain() {
  if (closed_) return;
  draining_ = true;
  asio::error_code ignored;
  if (reading_) socket_.cancel(ignored);  // the read handler then answers what is buffered
  pump();
}

void Connection::check_timeouts(Clock::time_point now, const ServerOptions& o) {
  if (closed_) return;
  const bool pending = out_end_ > out_begin_;
  // While replies are pending we may have stopped reading (backpressure): the incomplete frame
  // then waits on us, and the send timeout is the one that applies.
  if (pending) {
    if (o.send_timeout_s > 0 && now - last_send_progress_ > seconds(o.send_timeout_s)) {
      close(&ServerStats::send_timeouts);
    }
  } else if (o.frame_timeout_s > 0 && assembler_.partial_bytes() > 0 &&
             now - frame_started_ > seconds(o.frame_timeout_s)) {
    if (protocol_ == Protocol::kUndecided && !draining_) {
      refuse(truncated_hello(assembler_.buffered()));  // a hello begun and not finished
      ++server_.stats().stalled;
      pump();
    } else {
      close(&ServerStats::stalled);
    }
  } else if (o.idle_timeout_s > 0 && now - last_request_ > seconds(o.idle_timeout_s)) {
    close(&ServerStats::idle_closed);
  }
}

void Connection::compact_out() {
  if (out_begin_ == out_end_) {
    out_begin_ = out_end_ = 0;
  } else if (out_begin_ > 0 && !room_for_reply()) {
    std::copy(out_.begin() + static_cast<std::ptrdiff_t>(out_begin_),
              out_.begin() + static_cast<std::ptrdiff_t>(out_end_), out_.begin());
    out_end_ -= out_begin_;
    out_begin_ = 0;
  }
}

void Connection::pump() {
  if (closed_) return;
  // Answer whole frames while the backlog has room; the rest wait in the assembler, and we stop
  // reading until the client drains its replies (bounded memory for clients that never read).
  compact_out();
  const bool decided = protocol_ != Protocol::kUndecided || decide_protocol();
  while (decided && !closing_ && room_for_reply()) {
    const std::byte* frame = assembler_.next_frame();
    if (!frame) break;
    // A hello where a frame was due: the v1 exception (8 bytes no glove sends) that lets a
    // confused client be told instead of answered with a pose of garbage.
    if (is_hello_magic(frame)) {
      refuse(late_hello(frames_));
      break;
    }
    if (protocol_ == Protocol::kV1) {
      RequestInputs in = decode_request(frame);
      const RequestInputs raw = in;
      sanitizer_.apply(in);
      // The smoothing filter's frame time: when the read that completed a request arrived
      // (docs/wire-protocol.md); requests of one read share it.
      stream_.predict(in.data(), angles_.data(),
                      std::chrono::duration<double>(last_request_.time_since_epoch()).count());
      encode_reply(angles_, out_.data() + out_end_);
      if (recorder_) record(raw, std::numeric_limits<double>::quiet_NaN(), -1);
    } else {
      answer_v2(frame);
    }
    out_end_ += reply_size_;
    ++frames_;
    ++server_.stats().requests;
    compact_out();
  }
  if (!decided && draining_ && assembler_.buffered() > 0 && !closing_) {
    refuse(truncated_hello(assembler_.buffered()));  // the client ended mid-hello
  }
  flush();
  if (closed_) return;
  if (draining_ || closing_) {
    if (!reading_ && !writing_ && out_begin_ == out_end_ && (closing_ || assembler_.frames_ready() == 0)) {
      asio::error_code ignored;
      socket_.shutdown(tcp::socket::shutdown_both, ignored);
      close(nullptr);
    }
    return;
  }
  if (!reading_ && room_for_reply() && !assembler_.full()) start_read();
}

bool Connection::decide_protocol() {
  const HelloParse p = parse_hello(assembler_.peek());
  switch (p.state) {
    case HelloState::kNotHello:
      assembler_.set_frame_bytes(kRequestBytes);
      protocol_ = Protocol::kV1;
      hello_.mirror = server_.options().filters.mirror;
      hello_.smooth = server_.options().filters.smooth;
      if (hello_.smooth) {
        hello_.min_cutoff_hz = server_.options().filters.one_euro.min_cutoff_hz;
        hello_.beta = server_.options().filters.one_euro.beta;
      }
      start_recording(1);
      return true;
    case HelloState::kNeedMore:
      // Timed as one frame: the frame timeout then closes a hello that never completes.
      if (assembler_.buffered() > 0) assembler_.set_frame_bytes(kHelloBytes);
      return false;
    case HelloState::kRefused:
      refuse(p);
      return false;
    case HelloState::kAccepted:
      break;
  }
  hello_ = p.options;
  assembler_.pop(kHelloBytes);
  assembler_.set_frame_bytes(hello_.request_bytes());
  // Built here, not per request: the stream's workspace and the filter's state are this
  // connection's own, whatever the server's defaults.
  stream_ = Predictor::Stream(server_.predictor(), hello_.filters());
  protocol_ = Protocol::kV2;
  reply_size_ = v2_reply_bytes(server_.predictor().n_angles());
  ++server_.stats().v2;
  ServerHello h;
  h.accepted = true;
  h.status = server_.options().model_unfinished ? kStatusUnfinished : kStatusOk;
  h.n_angles = static_cast<std::uint16_t>(server_.predictor().n_angles());
  h.options = hello_;
  h.text = server_.predictor().summary();
  const std::vector<std::byte> msg = encode_server_hello(h);
  std::copy(msg.begin(), msg.end(), out_.begin() + static_cast<std::ptrdiff_t>(out_end_));
  out_end_ += msg.size();
  start_recording(2);
  return true;
}

void Connection::start_recording(int version) {
  const std::string& dir = server_.options().record_dir;
  if (dir.empty()) return;
  try {
    recorder_ = std::make_unique<SessionRecorder>(dir, accepted_wall_, ordinal_, version, hello_,
                                                  server_.predictor().layout(), server_.predictor().summary());
    ++server_.stats().recordings;
  } catch (const std::exception& e) {
    ++server_.stats().record_errors;
    std::fprintf(stderr, "handretarget-predict: warning: connection %llu is not recorded: %s\n",
                 static_cast<unsigned long long>(ordinal_), e.what());
  }
}

void Connection::record(const RequestInputs& raw, double sender_s, int status) {
  try {
    recorder_->row(std::chrono::duration<double>(last_request_ - accepted_).count(), sender_s, raw, status, angles_);
  } catch (const std::exception& e) {
    ++server_.stats().record_errors;
    std::fprintf(stderr, "handretarget-predict: warning: recording of connection %llu stopped: %s\n",
                 static_cast<unsigned long long>(ordinal_), e.what());
    recorder_.reset();
  }
}

void Connection::flush_recording() {
  if (!recorder_) return;
  try {
    recorder_->flush();
  } catch (const std::exception& e) {
    ++server_.stats().record_errors;
    std::fprintf(stderr, "handretarget-predict: warning: recording of connection %llu stopped: %s\n",
                 static_cast<unsigned long long>(ordinal_), e.what());
    recorder_.reset();
  }
}

void Connection::refuse(const HelloParse& why) {
  ServerHello h;
  h.accepted = false;
  h.status = server_.options().model_unfinished ? kStatusUnfinished : kStatusOk;
  h.n_angles = static_cast<std::uint16_t>(server_.predictor().n_angles());
  h.options = why.options;
  h.text = why.reason;
  const std::vector<std::byte> msg = encode_server_hello(h);
  // Every reply is room_for_reply()-checked, so after moving the unsent bytes to the front at
  // least kMessageRoom is free.
  if (out_begin_ > 0) {
    std::copy(out_.begin() + static_cast<std::ptrdiff_t>(out_begin_), out_.begin() + static_cast<std::ptrdiff_t>(out_end_),
              out_.begin());
    out_end_ -= out_begin_;
    out_begin_ = 0;
  }
  std::copy(msg.begin(), msg.end(), out_.begin() + static_cast<std::ptrdiff_t>(out_end_));
  out_end_ += msg.size();
  ++server_.stats().hellos_refused;
  closing_ = true;
  assembler_.clear();
  asio::error_code ignored;
  if (reading_) socket_.cancel(ignored);  // nothing more is read; the handler pumps
}

void Connection::answer_v2(const std::byte* frame) {
  RequestInputs in;
  double sender_time = 0.0;
  decode_v2_request(frame, hello_.timestamps, in, sender_time);
  const RequestInputs raw = in;
  std::uint8_t status = server_.options().model_unfinished ? kStatusUnfinished : kStatusOk;
  const SanitizerCounts before = sanitizer_.counts();
  sanitizer_.apply(in);
  if (sanitizer_.counts().clamped != before.clamped) status |= kStatusClamped;
  if (sanitizer_.counts().replaced != before.replaced) status |= kStatusNotFinite;
  double t = std::chrono::duration<double>(last_request_.time_since_epoch()).count();
  if (hello_.timestamps) {
    // A non-finite time repeats the last one: the filter counts it as its last interval.
    if (std::isfinite(sender_time)) {
      last_sender_time_ = sender_time;
    } else {
      status |= kStatusNotFinite;
    }
    t = last_sender_time_;
  }
  const std::uint64_t held = stream_.non_finite_outputs();
  stream_.predict(in.data(), angles_.data(), t);
  if (stream_.non_finite_outputs() != held) status |= kStatusReplyHeld;
  encode_v2_reply(status, angles_, out_.data() + out_end_);
  if (recorder_) record(raw, sender_time, status);
}

void Connection::flush() {
  if (writing_ || out_begin_ == out_end_) return;
  asio::error_code ec;
  // Non-blocking send straight away: usually the whole reply goes in this one syscall, with
  // MSG_NOSIGNAL (asio adds it on Linux; SIGPIPE is also ignored process-wide).
  const std::size_t n = socket_.write_some(asio::buffer(out_.data() + out_begin_, out_end_ - out_begin_), ec);
  if (ec && ec != asio::error::would_block && ec != asio::error::try_again) {
    close(&ServerStats::errors);
    return;
  }
  if (n > 0) {
    out_begin_ += n;
    last_send_progress_ = Clock::now();
  }
  if (out_begin_ == out_end_) {
    out_begin_ = out_end_ = 0;
    return;
  }
  // The kernel's send buffer is full: wait for room. The send timeout counts from the last
  // progress, so a client that reads slowly but steadily is kept.
  writing_ = true;
  socket_.async_wait(tcp::socket::wait_write, [self = shared_from_this()](const asio::error_code& e) {
    self->writing_ = false;
    if (self->closed_) return;
    if (e && e != asio::error::operation_aborted) {
      self->close(&ServerStats::errors);
      return;
    }
    self->pump();
  });
}

void Connection::on_received(std::size_t n) {
  const std::size_t partial_before = assembler_.partial_bytes();
  assembler_.commit(n);
  const Clock::time_point now = Clock::now();
  if (partial_before + n >= assembler_.frame_bytes()) {
    // At least one frame completed; any bytes left over began the next frame in this read.
    last_request_ = frame_started_ = now;
    completed_any_ = true;
  } else if (partial_before == 0) {
    frame_started_ = now;
  }
}

void Connection::start_read() {
  reading_ = true;
  const std::span<std::byte> space = assembler_.prepare();
  socket_.async_read_some(asio::buffer(space.data(), space.size()),
                          [self = shared_from_this()](const asio::error_code& ec, std::size_t n) {
                            self->reading_ = false;
                            if (self->closed_) return;
                            if (ec == asio::error::operation_aborted) {
                              self->pump();  // drain() cancelled the read
                              return;
                            }
                            if (ec == asio::error::eof) {
                              // Half-close: answer the whole frames received, then close; a
                              // trailing partial frame is dropped.
                              self->draining_ = true;
                              self->pump();
                              return;
                            }
                            if (ec) {
                              self->close(&ServerStats::errors);  // reset, possibly mid-frame
                              return;
                            }
                            self->on_received(n);
                            self->pump();
                          });
}

}  // namespace

void validate(const ServerOptions& o) {
  if (o.max_clients < 1 || o.max_clients > kMaxClientsLimit) {
    throw std::invalid_argument("--max-clients " + std::to_string(o.max_clients) + " is out of range: it must be in 1.." +
                                std::to_string(kMaxClientsLimit));
  }
  check_range("--idle-timeout", o.idle_timeout_s, kMaxTimeoutS, "seconds", " (0 = never)");
  check_range("--frame-timeout", o.frame_timeout_s, kMaxTimeoutS, "seconds", " (0 = never)");
  check_range("--send-timeout", o.send_timeout_s, kMaxTimeoutS, "seconds", " (0 = never)");
  check_range("--drain-timeout", o.drain_timeout_s, kMaxTimeoutS, "seconds", "");
  check_range("--busy-poll", o.busy_poll_us, kMaxBusyPollUs, "microseconds", " (0 = always sleep)");
}

ServerStats run_server(const Predictor& predictor, const ServerOptions& options,
                       const std::function<void(const std::string& address)>& on_ready) {
  validate(options);
  platform::prepare_process(options.max_clients);
  // Per-connection allocations are caught where they happen (that client is dropped); this turns
  // a failure anywhere else into one line instead of a bare "std::bad_alloc".
  try {
    if (!options.record_dir.empty()) {
      std::error_code ec;
      std::filesystem::create_directories(utf8_path(options.record_dir), ec);
      if (ec) throw std::runtime_error("--record " + options.record_dir + ": cannot create the directory (" + ec.message() + ")");
      const std::string why = directory_write_error(options.record_dir);
      if (!why.empty()) throw std::runtime_error("--record " + options.record_dir + ": cannot write files there (" + why + ")");
    }
    Server server(predictor, options);
    const std::string address = server.listen();
    on_ready(address);
    return server.run();
  } catch (const std::bad_alloc&) {
    throw std::runtime_error("out of memory in the server (--max-clients " + std::to_string(options.max_clients) +
                             "; each connected client needs about 70 KiB plus the model's workspace)");
  }
}

}  // namespace handretarget::app
