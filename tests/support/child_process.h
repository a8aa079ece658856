// Runs one of the project's programs as a child process, its stdout and stderr on pipes, with a
// deadline on every wait. One implementation per system: child_process_posix.cpp (fork/exec,
// signals, /proc) and child_process_windows.cpp (CreateProcessW, console control events,
// TerminateProcess, the process's handle count). Arguments are UTF-8.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace handretarget::test {

using TestClock = std::chrono::steady_clock;

inline int remaining_ms(TestClock::time_point deadline) {
  const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - TestClock::now()).count();
  return left < 0 ? 0 : static_cast<int>(left);
}

inline TestClock::time_point after_s(double s) {
  return TestClock::now() + std::chrono::duration_cast<TestClock::duration>(std::chrono::duration<double>(s));
}

class ChildProcess {
 public:
  enum class Stream { kStdout, kStderr };

  // max_fds > 0 (POSIX only): the child runs with RLIMIT_NOFILE soft and hard set to it (as
  // `prlimit -n`), so it cannot raise it back. Throws std::runtime_error if it cannot start.
  ChildProcess(const std::string& program, const std::vector<std::string>& args, long max_fds = 0);
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  ~ChildProcess();  // kills the child if it still runs

  // Appends what arrives on the stream to out until a '\n' is in out, EOF, or the deadline.
  // Returns false at EOF.
  bool read_some(Stream stream, std::string& out, TestClock::time_point deadline);
  // Exit status, 128 + signal if killed by one (POSIX), or nullopt if still running at the deadline.
  std::optional<int> wait_exit(double timeout_s);
  bool running() const;

  // Ask it to stop as a user would. Windows has no SIGTERM; of its console events only Ctrl+C
  // can be sent to one process and is delivered by Wine too (Ctrl+Break is refused there), so
  // both send Ctrl+C: the child runs in a console of its own, which the test attaches to briefly.
  void interrupt();  // SIGINT / Ctrl+C
  void terminate();  // SIGTERM / Ctrl+C
#ifndef _WIN32
  void signal(int sig);
#endif
  void kill();       // SIGKILL / TerminateProcess: no chance to clean up

  long pid() const;
  // Open descriptors (POSIX, /proc/PID/fd) or kernel handles (Windows) of the child; sockets
  // count in both. -1 if unknown.
  int handle_count() const;
  long rss_kib() const;       // resident / working-set size, -1 if unknown
  double cpu_seconds() const; // user + system CPU time so far

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// True in a Windows build running under Wine (its ntdll exports wine_get_version), whose
// timings are Wine's, not Windows' (docs/windows.md).
bool running_under_wine();

}  // namespace handretarget::test
