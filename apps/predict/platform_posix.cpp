// The server's POSIX side (platform.h): signals, SO_REUSEADDR, the descriptor limit.
#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include "platform.h"

namespace handretarget::app::platform {

namespace {

// Descriptors the server holds besides its clients: stdio, epoll, its eventfd and timerfd, the
// signal pipe, the listening socket and the spare (DescriptorReserve), with room to spare.
constexpr int kFdsBesideClients = 16;

// Every client needs a descriptor. Like Redis, raise the soft limit as far as the hard limit
// allows; if that is still short, say so: clients past it are closed at once (DescriptorReserve).
void ensure_fd_limit(int max_clients) {
  rlimit rl{};
  if (::getrlimit(RLIMIT_NOFILE, &rl) != 0) return;
  const rlim_t need = static_cast<rlim_t>(max_clients) + kFdsBesideClients;
  if (rl.rlim_cur == RLIM_INFINITY || rl.rlim_cur >= need) return;
  const rlim_t hard = rl.rlim_max;
  rlimit raised = rl;
  raised.rlim_cur = hard == RLIM_INFINITY ? need : std::min(need, hard);
  if (raised.rlim_cur > rl.rlim_cur && ::setrlimit(RLIMIT_NOFILE, &raised) == 0) rl = raised;
  if (rl.rlim_cur < need) {
    const long room = std::max(0L, static_cast<long>(rl.rlim_cur) - kFdsBesideClients);
    std::fprintf(stderr,
                 "handretarget-predict: warning: the open-file limit is %ld descriptors (ulimit -n, and its hard "
                 "limit), room for at least %ld of --max-clients %d; clients past it are closed at once\n",
                 static_cast<long>(rl.rlim_cur), room, max_clients);
    std::fflush(stderr);
  }
}

}  // namespace

int io_concurrency_hint() {
  // One thread, no async resolve, one signal_set: asio may drop all its locking, so the request
  // path takes no lock at all (asio's concurrency_hint.hpp lists the conditions).
  return ASIO_CONCURRENCY_HINT_UNSAFE;
}

void prepare_process(int max_clients) {
  std::signal(SIGPIPE, SIG_IGN);  // belt and braces: asio sends with MSG_NOSIGNAL too
  ensure_fd_limit(max_clients);
}

struct StopRequests::Impl {
  // SIGHUP (the terminal went away) drains like SIGTERM: its default action would kill the
  // process with replies still queued.
  Impl(asio::io_context& io, std::function<void(int)> f) : signals(io, SIGINT, SIGTERM, SIGHUP), on_stop(std::move(f)) {}
  void wait() {
    signals.async_wait([this](const asio::error_code& ec, int sig) {
      if (ec) return;
      wait();  // keep listening for the forcing second signal
      on_stop(sig);
    });
  }
  asio::signal_set signals;
  std::function<void(int)> on_stop;
};

StopRequests::StopRequests(asio::io_context& io, std::function<void(int)> on_stop)
    : impl_(std::make_unique<Impl>(io, std::move(on_stop))) {
  impl_->wait();
}

StopRequests::~StopRequests() = default;

void StopRequests::cancel() {
  asio::error_code ignored;
  impl_->signals.cancel(ignored);
}

void claim_port(asio::ip::tcp::acceptor& acceptor, asio::error_code& ec) {
  acceptor.set_option(asio::ip::tcp::acceptor::reuse_address(true), ec);
}

std::string error_text(const asio::error_code& ec) { return ec.message(); }

DescriptorReserve::DescriptorReserve() : spare_(::open("/dev/null", O_RDONLY | O_CLOEXEC)) {}

DescriptorReserve::~DescriptorReserve() {
  if (spare_ >= 0) ::close(spare_);
}

bool DescriptorReserve::out_of_descriptors(const asio::error_code& ec) {
  return ec == asio::error::no_descriptors || (ec.category() == asio::system_category() && ec.value() == ENFILE);
}

std::uint64_t DescriptorReserve::shed(asio::ip::tcp::acceptor& acceptor) {
  if (spare_ >= 0) {
    ::close(spare_);
    spare_ = -1;
  }
  std::uint64_t shed = 0;
  for (int i = 0; i < 1000; ++i) {
    const int fd = ::accept(acceptor.native_handle(), nullptr, nullptr);
    if (fd < 0) {
      if (errno == EINTR || errno == ECONNABORTED) continue;
      break;  // EAGAIN: the queue is empty; EMFILE: no spare to use
    }
    ::close(fd);
    ++shed;
  }
  spare_ = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
  return shed;
}

}  // namespace handretarget::app::platform
