#include <dirent.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "support/child_process.h"

namespace handretarget::test {

struct ChildProcess::Impl {
  pid_t pid = -1;
  int out = -1, err = -1;
  bool exited = false;
};

ChildProcess::ChildProcess(const std::string& program, const std::vector<std::string>& args, long max_fds)
    : impl_(std::make_unique<Impl>()) {
  int out[2], err[2];
  if (::pipe2(out, O_CLOEXEC) != 0 || ::pipe2(err, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
  std::vector<std::string> argv_storage{program};
  argv_storage.insert(argv_storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_storage) argv.push_back(a.data());
  argv.push_back(nullptr);
  impl_->pid = ::fork();
  if (impl_->pid < 0) throw std::runtime_error("fork failed");
  if (impl_->pid == 0) {
    ::dup2(out[1], STDOUT_FILENO);
    ::dup2(err[1], STDERR_FILENO);
    if (max_fds > 0) {
      const rlimit rl{static_cast<rlim_t>(max_fds), static_cast<rlim_t>(max_fds)};
      if (::setrlimit(RLIMIT_NOFILE, &rl) != 0) ::_exit(126);
    }
    ::execv(program.c_str(), argv.data());
    ::_exit(127);
  }
  ::close(out[1]);
  ::close(err[1]);
  impl_->out = out[0];
  impl_->err = err[0];
}

ChildProcess::~ChildProcess() {
  if (running()) {
    ::kill(impl_->pid, SIGKILL);
    ::waitpid(impl_->pid, nullptr, 0);
  }
  ::close(impl_->out);
  ::close(impl_->err);
}

bool ChildProcess::read_some(Stream stream, std::string& out, TestClock::time_point deadline) {
  const int fd = stream == Stream::kStdout ? impl_->out : impl_->err;
  pollfd p{fd, POLLIN, 0};
  while (::poll(&p, 1, remaining_ms(deadline)) > 0) {
    char buf[4096];
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n <= 0) return false;
    out.append(buf, static_cast<std::size_t>(n));
    if (out.find('\n') != std::string::npos) return true;
  }
  return true;
}

std::optional<int> ChildProcess::wait_exit(double timeout_s) {
  const auto deadline = after_s(timeout_s);
  for (;;) {
    int status = 0;
    const pid_t r = ::waitpid(impl_->pid, &status, WNOHANG);
    if (r == impl_->pid) {
      impl_->exited = true;
      if (WIFEXITED(status)) return WEXITSTATUS(status);
      if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
      return -1;
    }
    if (TestClock::now() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

bool ChildProcess::running() const { return !impl_->exited && impl_->pid > 0; }
void ChildProcess::interrupt() { ::kill(impl_->pid, SIGINT); }
void ChildProcess::terminate() { ::kill(impl_->pid, SIGTERM); }
void ChildProcess::signal(int sig) { ::kill(impl_->pid, sig); }
void ChildProcess::kill() { ::kill(impl_->pid, SIGKILL); }
long ChildProcess::pid() const { return impl_->pid; }
bool running_under_wine() { return false; }

int ChildProcess::handle_count() const {
  int n = 0;
  const std::string dir = "/proc/" + std::to_string(impl_->pid) + "/fd";
  DIR* d = ::opendir(dir.c_str());
  if (d == nullptr) return -1;
  while (dirent* e = ::readdir(d)) n += e->d_name[0] != '.';
  ::closedir(d);
  return n;
}

long ChildProcess::rss_kib() const {
  std::ifstream f("/proc/" + std::to_string(impl_->pid) + "/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

// /proc/PID/stat fields 14 and 15 (utime, stime) in clock ticks.
double ChildProcess::cpu_seconds() const {
  std::ifstream f("/proc/" + std::to_string(impl_->pid) + "/stat");
  std::string stat((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  std::istringstream rest(stat.substr(stat.rfind(')') + 2));  // after "pid (comm) "
  std::string field;
  unsigned long long utime = 0, stime = 0;
  for (int i = 3; i <= 15 && rest >> field; ++i) {
    if (i == 14) utime = std::stoull(field);
    if (i == 15) stime = std::stoull(field);
  }
  return static_cast<double>(utime + stime) / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

}  // namespace handretarget::test
