// POSIX special files for tests of outputs and inputs that are not regular files: FIFOs, device
// nodes, sockets, and a thread that feeds a FIFO (a pipe given as a path, like `<(cat x)`).
// Every wait is bounded: a FIFO writer gives up when no reader comes or a reader stops reading.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>

namespace handretarget::test {

inline void make_fifo(const std::string& path) {
  if (::mkfifo(path.c_str(), 0666) != 0) throw std::runtime_error("mkfifo " + path + ": " + std::strerror(errno));
}

// A character device with /dev/null's numbers (1, 3); false where the system does not allow it
// (no CAP_MKNOD, as in most unprivileged containers).
inline bool make_null_device(const std::string& path) {
  return ::mknod(path.c_str(), S_IFCHR | 0666, makedev(1, 3)) == 0;
}

// A listening Unix socket's file; the descriptor stays open until the test process ends.
inline void make_socket_file(const std::string& path) {
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  if (path.size() >= sizeof a.sun_path) throw std::runtime_error("socket path too long: " + path);
  std::memcpy(a.sun_path, path.c_str(), path.size() + 1);
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    throw std::runtime_error("bind " + path + ": " + std::strerror(errno));
  }
}

// "fifo", "char", "block", "socket", "dir", "file", "symlink" or "missing" (lstat: the path itself).
inline std::string kind_of(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) return "missing";
  if (S_ISFIFO(st.st_mode)) return "fifo";
  if (S_ISCHR(st.st_mode)) return "char";
  if (S_ISBLK(st.st_mode)) return "block";
  if (S_ISSOCK(st.st_mode)) return "socket";
  if (S_ISDIR(st.st_mode)) return "dir";
  if (S_ISLNK(st.st_mode)) return "symlink";
  return "file";
}

// Writes into the FIFO at path from a thread: the chunks next() returns (an empty one ends the
// stream), until the reader closes its end (EPIPE: SIGPIPE is blocked on this thread) or
// timeout_s passes. written() is what the reader could have read.
class FifoWriter {
 public:
  FifoWriter(std::string path, std::function<std::string()> next, double timeout_s = 10.0)
      : path_(std::move(path)), next_(std::move(next)), timeout_s_(timeout_s), thread_([this] { run(); }) {}
  // The whole of bytes, once.
  static std::function<std::string()> once(std::string bytes) {
    auto done = std::make_shared<bool>(false);
    return [bytes = std::move(bytes), done]() {
      if (*done) return std::string();
      *done = true;
      return bytes;
    };
  }
  FifoWriter(const FifoWriter&) = delete;
  FifoWriter& operator=(const FifoWriter&) = delete;
  ~FifoWriter() { join(); }
  void join() {
    if (thread_.joinable()) thread_.join();
  }
  std::uint64_t written() const { return written_.load(); }
  bool reader_closed() const { return reader_closed_.load(); }
  bool opened() const { return opened_.load(); }

 private:
  void run() {
    sigset_t pipe_signal;
    sigemptyset(&pipe_signal);
    sigaddset(&pipe_signal, SIGPIPE);
    pthread_sigmask(SIG_BLOCK, &pipe_signal, nullptr);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s_);
    int fd = -1;
    // Non-blocking open: ENXIO until a reader opens the FIFO.
    while (fd < 0 && std::chrono::steady_clock::now() < deadline) {
      fd = ::open(path_.c_str(), O_WRONLY | O_NONBLOCK | O_CLOEXEC);
      if (fd < 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    if (fd < 0) return;
    opened_ = true;
    for (std::string chunk = next_(); !chunk.empty() && std::chrono::steady_clock::now() < deadline;
         chunk = next_()) {
      std::size_t off = 0;
      while (off < chunk.size() && std::chrono::steady_clock::now() < deadline) {
        const ssize_t n = ::write(fd, chunk.data() + off, chunk.size() - off);
        if (n > 0) {
          off += static_cast<std::size_t>(n);
          written_ += static_cast<std::uint64_t>(n);
        } else if (n < 0 && errno == EAGAIN) {
          pollfd p{fd, POLLOUT, 0};
          ::poll(&p, 1, 10);
        } else if (n < 0 && errno == EINTR) {
          continue;
        } else {
          reader_closed_ = errno == EPIPE;
          ::close(fd);
          return;
        }
      }
    }
    ::close(fd);
  }

  std::string path_;
  std::function<std::string()> next_;
  double timeout_s_;
  std::atomic<std::uint64_t> written_{0};
  std::atomic<bool> reader_closed_{false};
  std::atomic<bool> opened_{false};
  std::thread thread_;
};

}  // namespace handretarget::test
