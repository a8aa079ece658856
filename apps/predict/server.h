// The TCP front end of handretarget-predict: the only networking code in the project.
//
// One asio event loop on one thread serves every connection with non-blocking sockets. Each
// connection owns a FrameAssembler, an InputSanitizer and a Predictor::Stream, so a request
// costs one read and one write syscall in the common case and no heap allocation or lock in our
// code. Limits and shutdown behaviour are in docs/wire-protocol.md. What differs between POSIX
// and Windows (stop requests, port claiming, the descriptor limit) is in platform.h.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

#include "handretarget/serve/hello.h"
#include "handretarget/serve/predictor.h"
#include "handretarget/serve/protocol.h"

namespace handretarget::app {

// Upper bounds of the options (docs/reliability.md, "The server: limits and timeouts"). They
// keep every duration representable as a steady_clock count (nanoseconds in int64 overflow past
// ~292 years) and every allocation made at start-up small.
inline constexpr int kMaxClientsLimit = 10000;    // a connected slot costs ~70 KiB and one descriptor
inline constexpr double kMaxTimeoutS = 86400.0;   // one day, for every timeout
inline constexpr double kMaxBusyPollUs = 1e6;     // one second
// When every slot is taken, a newcomer replaces the connection that has gone longest without a
// complete request; one that completed a request within this many seconds is never replaced.
inline constexpr double kEvictionGraceS = 1.0;

struct ServerOptions {
  std::string host = "127.0.0.1";
  unsigned short port = 65432;        // 0: let the OS pick (printed in the ready line)
  bool allow_remote = false;          // needed to bind anything but a loopback address
  int max_clients = 64;               // 1..kMaxClientsLimit; see kEvictionGraceS for the next one
  double idle_timeout_s = 30.0;       // no complete request (since connect) for this long -> close; 0 = never
  double frame_timeout_s = 2.0;       // a frame started and not completed for this long -> close; 0 = never
  double send_timeout_s = 10.0;       // replies pending and no send progress for this long -> close; 0 = never
  double drain_timeout_s = 5.0;       // after SIGINT/SIGTERM/SIGHUP, force-close whatever is left
  std::size_t max_backlog_bytes = 64 * 1024;  // unsent replies per connection before we stop reading
  // After the last event, keep polling the sockets (non-blocking) this long before sleeping in
  // epoll. A client in a tight loop then never waits for the server thread to be woken (on this
  // VM a wake-up is ~8 us of a ~27 us loopback round trip); an idle server spins this long once
  // and sleeps. 0 = always block.
  double busy_poll_us = 50.0;
  // What each connection's stream does to a reply after the model (--smooth, --mirror); off by
  // default, so existing clients see no change.
  PoseFilterOptions filters;
  // The model is an unfinished training run's checkpoint (served with --allow-incomplete): v2
  // replies and hellos carry kStatusUnfinished.
  bool model_unfinished = false;
  // serve --record DIR: each connection's requests and replies in DIR (recorder.h); empty: off.
  std::string record_dir;
};

// Throws std::invalid_argument naming the option (as its command-line flag) and the accepted
// range when a value is out of range: every duration must be finite, >= 0 and at most its maximum
// (NaN, inf and 1e300 are refused, not turned into "never" or an overflowed deadline).
void validate(const ServerOptions& options);

struct ServerStats {
  std::uint64_t requests = 0;
  std::uint64_t accepted = 0;
  std::uint64_t rejected = 0;       // over max_clients, every connection inside its grace
  std::uint64_t evicted = 0;        // replaced by a newcomer when every slot was taken
  std::uint64_t fd_limit = 0;       // accepted and closed at once: out of file descriptors
  std::uint64_t idle_closed = 0;
  std::uint64_t stalled = 0;        // a frame not completed within frame_timeout
  std::uint64_t send_timeouts = 0;
  std::uint64_t errors = 0;         // connections ended by a socket error (reset, ...)
  std::uint64_t v2 = 0;             // connections whose hello was accepted (protocol v2)
  std::uint64_t hellos_refused = 0; // bad hellos (and hellos after frames): error message, then closed
  std::uint64_t recordings = 0;     // files written by --record
  std::uint64_t record_errors = 0;  // recordings stopped by a failed create or write (warned on stderr)
  SanitizerCounts inputs;
};

// Validates the options, raises the process's open-file soft limit if max_clients needs it (a
// warning on stderr if the hard limit is too low), binds, calls on_ready("<address> port <n>")
// once listening, and serves until SIGINT/SIGTERM/SIGHUP, then drains and returns the totals. A
// second signal exits the process at once (status 2). Throws std::invalid_argument for options
// out of range, std::runtime_error with a one-line message when it cannot listen (e.g. port in
// use), the host needs --allow-remote, or memory runs out.
ServerStats run_server(const Predictor& predictor, const ServerOptions& options,
                       const std::function<void(const std::string& address)>& on_ready);

}  // namespace handretarget::app
