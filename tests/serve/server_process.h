// Helpers for the server tests: run handretarget-predict as a child process
// (support/child_process.h), and small loopback clients with a timeout on every wait. Every loop
// is bounded in count and time. POSIX sockets or Winsock; the few differences are the short
// #ifdef blocks in TestClient.
#pragma once

#ifdef _WIN32
#include <winsock2.h>
#include <ws2tcpip.h>
#else
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>
#endif

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <optional>
#include <regex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "support/child_process.h"
#include "support/sanitizer.h"

namespace handretarget::test {

class ServerProcess {
 public:
  // max_fds > 0 (POSIX only): the child runs with RLIMIT_NOFILE soft and hard set to it.
  explicit ServerProcess(const std::vector<std::string>& args, long max_fds = 0)
      : child_(HANDRETARGET_PREDICT_BIN, args, max_fds) {}

  // Waits for the ready line "... listening on ADDR port N; ..." and returns N (0 on failure).
  int wait_ready(double timeout_s = 10.0) {
    const auto deadline = after_s(timeout_s);
    static const std::regex port_re(R"(listening on \S+ port (\d+))");
    while (TestClock::now() < deadline) {
      const bool open = child_.read_some(ChildProcess::Stream::kStdout, stdout_, deadline);
      std::smatch m;
      if (std::regex_search(stdout_, m, port_re)) return port_ = std::stoi(m[1]);
      if (!open) break;
    }
    return 0;
  }

  static constexpr bool kSanitizerBuild = handretarget::testing::kSanitizerBuild;

  // Exit status, 128 + signal if killed by one, or nullopt if still running at the deadline.
  // Sanitizer builds get kExitAllowanceS more: their exit alone (LeakSanitizer's scan) takes
  // 1-4 s on a loaded 2-core machine, which says nothing about how fast the server drains.
  std::optional<int> wait_exit(double timeout_s) { return child_.wait_exit(timeout_s + kExitAllowanceS); }
  // True if the process is still running after timeout_s (for checks that it has not exited).
  bool running_after(double timeout_s) { return !child_.wait_exit(timeout_s).has_value(); }

 private:
  static constexpr double kExitAllowanceS = kSanitizerBuild ? 30.0 : 0.0;

 public:
  std::string read_stderr(double timeout_s = 1.0) {
    const auto deadline = after_s(timeout_s);
    std::string s;
    while (child_.read_some(ChildProcess::Stream::kStderr, s, deadline) && TestClock::now() < deadline) {
    }
    return s;
  }
  const std::string& stdout_text() const { return stdout_; }
  // Everything printed on stdout so far, waiting for EOF (the process exited) up to the timeout.
  const std::string& read_stdout(double timeout_s = 2.0) {
    const auto deadline = after_s(timeout_s);
    while (child_.read_some(ChildProcess::Stream::kStdout, stdout_, deadline) && TestClock::now() < deadline) {
    }
    return stdout_;
  }
  void stop() { child_.terminate(); }       // SIGTERM / Ctrl+C
  void interrupt() { child_.interrupt(); }  // SIGINT / Ctrl+C
#ifndef _WIN32
  void signal(int sig) { child_.signal(sig); }
#endif
  bool running() const { return child_.running(); }
  int port() const { return port_; }
  ChildProcess& process() { return child_; }

  // Open descriptors (POSIX) or handles (Windows) of the server process, sockets included; -1
  // if the system does not tell (Wine).
  int fd_count() const { return child_.handle_count(); }
  // Waits until fd_count() == target; returns the last count seen.
  int wait_fd_count(int target, double timeout_s) const {
    const auto deadline = after_s(timeout_s);
    int n = fd_count();
    while (n != target && TestClock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      n = fd_count();
    }
    return n;
  }
  long rss_kib() const { return child_.rss_kib(); }
  double cpu_seconds() const { return child_.cpu_seconds(); }

 private:
  ChildProcess child_;
  int port_ = 0;
  std::string stdout_;
};

// A loopback TCP client whose every wait has a deadline. The socket is non-blocking; waits are
// poll() (WSAPoll on Windows).
class TestClient {
 public:
#ifdef _WIN32
  using Native = SOCKET;
  static constexpr Native kNone = INVALID_SOCKET;
#else
  using Native = int;
  static constexpr Native kNone = -1;
#endif

  explicit TestClient(int port, int rcvbuf = 0) {
    fd_ = open_socket();
    if (fd_ == kNone) throw std::runtime_error("socket failed");
    if (rcvbuf > 0) ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, reinterpret_cast<const char*>(&rcvbuf), sizeof rcvbuf);
    int one = 1;
    ::setsockopt(fd_, IPPROTO_TCP, TCP_NODELAY, reinterpret_cast<const char*>(&one), sizeof one);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
      const std::string e = last_error_text();
      close_native(fd_);
      throw std::runtime_error("connect failed: " + e);
    }
    set_non_blocking(fd_);
  }
  TestClient(const TestClient&) = delete;
  TestClient& operator=(const TestClient&) = delete;
  TestClient(TestClient&& o) noexcept : fd_(o.fd_) { o.fd_ = kNone; }
  ~TestClient() {
    if (fd_ != kNone) close_native(fd_);
  }

  struct Ready {
    bool readable = false;
    bool writable = false;
  };
  // Waits up to ms for the socket to become readable (EOF and errors count) and/or writable, as
  // asked.
  Ready wait(bool want_read, bool want_write, int ms) const {
    pollfd p{fd_, static_cast<short>((want_read ? POLLIN : 0) | (want_write ? POLLOUT : 0)), 0};
    if (poll_native(&p, ms) <= 0) return {};
    return {want_read && (p.revents & (POLLIN | POLLHUP | POLLERR)) != 0,
            want_write && (p.revents & (POLLOUT | POLLHUP | POLLERR)) != 0};
  }
  bool readable(int ms) const { return wait(true, false, ms).readable; }
  bool writable(int ms) const { return wait(false, true, ms).writable; }
  // One non-blocking send / recv: bytes moved, 0 if it would block (recv: -2 at EOF), -1 on error.
  long try_send(const void* data, std::size_t n) {
#ifdef _WIN32
    const int k = ::send(fd_, static_cast<const char*>(data), static_cast<int>(std::min<std::size_t>(n, 1 << 30)), 0);
#else
    const ssize_t k = ::send(fd_, data, n, MSG_NOSIGNAL);
#endif
    if (k >= 0) return static_cast<long>(k);
    return would_block() ? 0 : -1;
  }
  long try_recv(void* data, std::size_t n) {
#ifdef _WIN32
    const int k = ::recv(fd_, static_cast<char*>(data), static_cast<int>(std::min<std::size_t>(n, 1 << 30)), 0);
#else
    const ssize_t k = ::recv(fd_, data, n, 0);
#endif
    if (k > 0) return static_cast<long>(k);
    if (k == 0) return -2;
    return would_block() ? 0 : -1;
  }
  // Waits up to timeout_s for room, then sends what fits: bytes sent, 0 if no room came, -1 on error.
  long send_some(const void* data, std::size_t n, double timeout_s) {
    if (!writable(static_cast<int>(timeout_s * 1000))) return 0;
    return try_send(data, n);
  }

  bool send_all(const void* data, std::size_t n, double timeout_s = 5.0) {
    const auto deadline = after_s(timeout_s);
    const char* p = static_cast<const char*>(data);
    while (n > 0) {
      if (!writable(remaining_ms(deadline))) return false;
      const long k = try_send(p, n);
      if (k < 0) return false;
      p += k;
      n -= static_cast<std::size_t>(k);
    }
    return true;
  }
  // Exactly n bytes before the deadline; false on timeout, EOF or error.
  bool recv_exact(void* data, std::size_t n, double timeout_s = 5.0) {
    const auto deadline = after_s(timeout_s);
    char* p = static_cast<char*>(data);
    while (n > 0) {
      if (!readable(remaining_ms(deadline))) return false;
      const long k = try_recv(p, n);
      if (k < 0) return false;
      p += k;
      n -= static_cast<std::size_t>(k);
    }
    return true;
  }
  // True if nothing arrives for timeout_s.
  bool quiet_for(double timeout_s) { return !readable(static_cast<int>(timeout_s * 1000)); }
  // True if the peer closes (EOF or reset) before the deadline; data on the way is discarded.
  bool closed_by_peer(double timeout_s, std::size_t* discarded = nullptr) {
    const auto deadline = after_s(timeout_s);
    for (;;) {
      if (!readable(remaining_ms(deadline))) return false;
      char buf[65536];
      const long k = try_recv(buf, sizeof buf);
      if (k == -2 || k == -1) return true;  // EOF or ECONNRESET
      if (k > 0 && discarded) *discarded += static_cast<std::size_t>(k);
    }
  }
  // Half-close: the peer reads EOF; this side can still read.
  void shutdown_send() {
#ifdef _WIN32
    ::shutdown(fd_, SD_SEND);
#else
    ::shutdown(fd_, SHUT_WR);
#endif
  }
  // Abortive close: SO_LINGER {1, 0} makes close() send a RST.
  void reset() {
    linger l{1, 0};
    ::setsockopt(fd_, SOL_SOCKET, SO_LINGER, reinterpret_cast<const char*>(&l), sizeof l);
    close_native(fd_);
    fd_ = kNone;
  }

 private:
  // Not inherited: a server started later must not hold this client's connection open.
#ifdef _WIN32
  static Native open_socket() {
    static const bool started = [] {
      WSADATA w;
      return ::WSAStartup(MAKEWORD(2, 2), &w) == 0;
    }();
    if (!started) throw std::runtime_error("WSAStartup failed");
    return ::WSASocketW(AF_INET, SOCK_STREAM, IPPROTO_TCP, nullptr, 0, WSA_FLAG_OVERLAPPED | WSA_FLAG_NO_HANDLE_INHERIT);
  }
  static void set_non_blocking(Native s) {
    u_long one = 1;
    ::ioctlsocket(s, FIONBIO, &one);
  }
  static int poll_native(pollfd* p, int ms) { return ::WSAPoll(p, 1, ms); }
  static void close_native(Native s) { ::closesocket(s); }
  static bool would_block() { return ::WSAGetLastError() == WSAEWOULDBLOCK; }
  static std::string last_error_text() { return "Winsock error " + std::to_string(::WSAGetLastError()); }
#else
  static Native open_socket() { return ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0); }
  static void set_non_blocking(Native s) { ::fcntl(s, F_SETFL, ::fcntl(s, F_GETFL) | O_NONBLOCK); }
  static int poll_native(pollfd* p, int ms) { return ::poll(p, 1, ms); }
  static void close_native(Native s) { ::close(s); }
  static bool would_block() { return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR; }
  static std::string last_error_text() { return std::strerror(errno); }
#endif

  Native fd_ = kNone;
};

}  // namespace handretarget::test
