// The TCP front end of handretarget-predict: the only networking code in the project.
//
// One asio event loop on one thread serves every connection with non-blocking sockets. Each
// connection owns a FrameAssembler, an InputSanitizer and a Predictor::Stream, so a request
// costs one read and one write syscall in the common case and no heap allocation or lock in our
// code. Limits and shutdown behaviour are in docs/wire-protocol.md. Porting to Windows means
// swapping only this layer's POSIX bits (SIGPIPE, the signal numbers); asio itself is portable.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

#include "handretarget/serve/predictor.h"
#include "handretarget/serve/protocol.h"

namespace handretarget::app {

struct ServerOptions {
  std::string host = "127.0.0.1";
  unsigned short port = 65432;        // 0: let the OS pick (printed in the ready line)
  bool allow_remote = false;          // needed to bind anything but a loopback address
  int max_clients = 64;               // the next client is closed at once
  double idle_timeout_s = 30.0;       // no bytes received for this long -> close; 0 = never
  double send_timeout_s = 10.0;       // replies pending and no send progress for this long -> close
  double drain_timeout_s = 5.0;       // after SIGINT/SIGTERM, force-close whatever is left
  std::size_t max_backlog_bytes = 64 * 1024;  // unsent replies per connection before we stop reading
  // After the last event, keep polling the sockets (non-blocking) this long before sleeping in
  // epoll. A client in a tight loop then never waits for the server thread to be woken (on this
  // VM a wake-up is ~8 us of a ~27 us loopback round trip); an idle server spins this long once
  // and sleeps. 0 = always block.
  double busy_poll_us = 50.0;
};

struct ServerStats {
  std::uint64_t requests = 0;
  std::uint64_t accepted = 0;
  std::uint64_t rejected = 0;       // over max_clients
  std::uint64_t idle_closed = 0;
  std::uint64_t send_timeouts = 0;
  std::uint64_t errors = 0;         // connections ended by a socket error (reset, ...)
  SanitizerCounts inputs;
};

// Binds, calls on_ready("<address> port <n>") once listening, and serves until SIGINT/SIGTERM,
// then drains and returns the totals. A second signal exits the process at once (status 2).
// Throws std::runtime_error with a one-line message when it cannot listen (e.g. port in use) or
// the host needs --allow-remote.
ServerStats run_server(const Predictor& predictor, const ServerOptions& options,
                       const std::function<void(const std::string& address)>& on_ready);

}  // namespace handretarget::app
