// What the server does differently on POSIX and Windows, behind a few small functions so that
// server.cpp is plain asio: how a stop is asked for, how the port is claimed, the wording of
// socket errors, and what happens at the descriptor limit. One implementation per system:
// platform_posix.cpp, platform_windows.cpp (apps/predict/CMakeLists.txt picks one).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include <asio.hpp>

namespace handretarget::app::platform {

// The io_context's concurrency hint. POSIX: no locking at all (one thread, and asio's
// signal_set wakes the loop through its own pipe). Windows: the console control handler runs
// on a thread the system creates and posts into the loop, so the scheduler keeps its lock.
int io_concurrency_hint();

// Before listening: POSIX ignores SIGPIPE and raises the open-file soft limit for max_clients
// (a warning on stderr if the hard limit is too low). Windows has no per-process descriptor
// limit for sockets, so nothing to do there.
void prepare_process(int max_clients);

// Calls on_stop(signal number) on the loop's thread each time a stop is asked for. POSIX:
// SIGINT, SIGTERM, SIGHUP. Windows: Ctrl+C (SIGINT), Ctrl+Break (SIGBREAK), and closing the
// console window, logoff or shutdown (SIGTERM); for those three Windows ends the process once the
// handler returns, so the handler waits while the loop drains (Windows allows it about 5 s).
class StopRequests {
 public:
  StopRequests(asio::io_context& io, std::function<void(int signal)> on_stop);
  StopRequests(const StopRequests&) = delete;
  StopRequests& operator=(const StopRequests&) = delete;
  ~StopRequests();
  void cancel();  // stop waiting (the drain is over)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Set on the acceptor before bind, so that only this process can listen on the port. POSIX:
// SO_REUSEADDR, so a restart binds while old connections sit in TIME_WAIT (Linux still refuses
// a second listener). Windows: SO_EXCLUSIVEADDRUSE, because there SO_REUSEADDR would let another
// process bind the same port and take connections meant for this one.
void claim_port(asio::ip::tcp::acceptor& acceptor, asio::error_code& ec);

// A socket error in Linux's words for the errors a user acts on (a port in use, an address that
// is not this machine's, permission denied), whatever the system; the system's text otherwise.
std::string error_text(const asio::error_code& ec);

// At the descriptor limit, pending connections would wait unanswered in the listen queue.
// POSIX holds one spare descriptor and, when accept fails with EMFILE/ENFILE, frees it to accept
// and close them one at a time (the trick of libev's documentation and libuv's
// uv__emfile_trick), so clients see EOF and can retry. Windows has no per-process limit: an
// accept that fails for lack of memory (WSAENOBUFS) is retried after a pause like any other
// failed accept, and shed() never has anything to do.
class DescriptorReserve {
 public:
  DescriptorReserve();
  DescriptorReserve(const DescriptorReserve&) = delete;
  DescriptorReserve& operator=(const DescriptorReserve&) = delete;
  ~DescriptorReserve();
  static bool out_of_descriptors(const asio::error_code& ec);
  // Accepts and closes up to 1000 pending connections (bounded so that a flood of connects
  // cannot starve the connected clients); returns how many. The acceptor is non-blocking.
  std::uint64_t shed(asio::ip::tcp::acceptor& acceptor);

 private:
  int spare_ = -1;
};

}  // namespace handretarget::app::platform
