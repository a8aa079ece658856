// Runs a function in a child process whose address space is capped a little above its current
// size, so an allocation of more than the headroom fails with std::bad_alloc at once, whatever
// the machine's memory and overcommit policy. Linux only; sanitizer builds reserve terabytes of
// shadow address space and cannot run under such a cap.
#pragma once

#include <cstdio>
#include <functional>
#include <string>

#include "support/sanitizer.h"

#if defined(__linux__)
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#endif

namespace handretarget::testing {

#if defined(__linux__)
inline constexpr bool kCanLimitMemory = !kSanitizerBuild;
#else
inline constexpr bool kCanLimitMemory = false;
#endif

// What f threw in the child: the exception's what(), "std::bad_alloc" for a bare bad_alloc, or
// "(returned)" if it returned. Empty when the child could not be started or limited.
inline std::string outcome_with_memory_limit(long headroom_bytes, const std::function<void()>& f) {
#if defined(__linux__)
  int fds[2];
  if (pipe(fds) != 0) return "";
  const pid_t pid = fork();
  if (pid < 0) return "";
  if (pid == 0) {
    close(fds[0]);
    std::string out = "(returned)";
    long pages = 0;
    if (FILE* statm = std::fopen("/proc/self/statm", "r")) {
      if (std::fscanf(statm, "%ld", &pages) != 1) pages = 0;
      std::fclose(statm);
    }
    const rlimit cap{static_cast<rlim_t>(pages * sysconf(_SC_PAGESIZE) + headroom_bytes), RLIM_INFINITY};
    if (pages == 0 || setrlimit(RLIMIT_AS, &cap) != 0) _exit(1);
    try {
      f();
    } catch (const std::bad_alloc&) {
      out = "std::bad_alloc";
    } catch (const std::exception& e) {
      out = e.what();
    }
    if (write(fds[1], out.data(), out.size()) < 0) _exit(1);
    _exit(0);
  }
  close(fds[1]);
  std::string got;
  char buf[512];
  for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) > 0;) got.append(buf, static_cast<std::size_t>(n));
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) && WEXITSTATUS(status) == 0 ? got : "";
#else
  (void)headroom_bytes;
  (void)f;
  return "";
#endif
}

}  // namespace handretarget::testing
