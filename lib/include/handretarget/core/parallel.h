// Worker threads for the core's large ops (matrix products, optimiser updates), scoped.
//
// While a ScopedThreads(n) lives on a thread, ops called from that thread split their work into
// n fixed parts and run them on n threads (the caller and n - 1 workers the guard owns). Each
// part always covers the same rows, so results are deterministic for a given thread count.
// Parts are claimed, not assigned: the caller takes any part no worker has started, so a
// worker that has lost its core (a busy machine) delays nothing. Without a guard, or with
// n = 1, everything runs inline on the caller. Workers poll briefly and then sleep, so an
// idle guard costs nothing.
#pragma once

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

namespace handretarget {

class ScopedThreads {
 public:
  explicit ScopedThreads(int threads);  // threads < 1 counts as 1
  ~ScopedThreads();
  ScopedThreads(const ScopedThreads&) = delete;
  ScopedThreads& operator=(const ScopedThreads&) = delete;
  int threads() const { return static_cast<int>(workers_.size()) + 1; }

  // Runs part(i) for i in [0, threads()); part 0 on the caller. Returns when all are done.
  // Parts must not throw (a worker that throws ends the process).
  template <typename F>
  void run(F&& part) {
    run_parts(&invoke<std::remove_reference_t<F>>, &part, false);
  }

  // Runs part(i) for i in [0, threads()) with part i on thread i (0 the caller, i the i-th
  // worker), all at once: parts may wait for each other (a barrier), which claimed parts (run)
  // must not, since the caller may run all of them in turn. Returns when all are done. Parts
  // must not throw.
  template <typename F>
  void run_team(F&& part) {
    run_parts(&invoke<std::remove_reference_t<F>>, &part, true);
  }

 private:
  template <typename F>
  static void invoke(void* f, int i) {
    (*static_cast<F*>(f))(i);
  }
  void run_parts(void (*fn)(void*, int), void* ctx, bool team);
  void worker(int index);
  // Claims and runs parts of the current call until none is left.
  void run_claimed();

  ScopedThreads* previous_;
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;
  void (*fn_)(void*, int) = nullptr;
  void* ctx_ = nullptr;
  std::atomic<int> parts_{0};  // parts of the current call
  std::atomic<unsigned> generation_{0};
  std::atomic<int> next_{0};  // next unclaimed part of the current call
  std::atomic<int> done_{0};  // parts of the current call finished
  // The generation of the current call when it is a team call (run_team), else 0.
  std::atomic<unsigned> team_generation_{0};
  std::atomic<bool> stop_{false};
};

// Threads available to ops on this thread: the innermost live ScopedThreads' count, else 1.
int current_threads();

// Splits [0, n) into current_threads() contiguous ranges (sizes rounded to a multiple of
// align) and runs body(begin, end) for each non-empty one in parallel; inline when single.
template <typename F>
void parallel_ranges(long n, long align, F&& body);

// Runs two independent pieces of work side by side: the scope's threads are shared between
// them (first gets threads / 2 of them, second the rest), and each piece is split into that many
// ranges of [0, n_first) / [0, n_second) as parallel_ranges would. With one thread, both run
// inline, first then second. For products whose operands differ (a layer's dx and dW), each
// thread then runs whole products instead of half of each.
template <typename F0, typename F1>
void parallel_ranges2(long n_first, F0&& first, long n_second, F1&& second, long align);

namespace detail {
ScopedThreads* current_scope();

// Part i of [0, n) split into `parts` contiguous ranges, each a multiple of align but the last.
inline std::pair<long, long> split_range(long n, long align, int parts, int i) {
  long chunk = (n + parts - 1) / parts;
  chunk = (chunk + align - 1) / align * align;
  const long b = std::min(n, chunk * i);
  return {b, std::min(n, b + chunk)};
}
}  // namespace detail

template <typename F>
void parallel_ranges(long n, long align, F&& body) {
  ScopedThreads* scope = detail::current_scope();
  const int parts = scope ? scope->threads() : 1;
  if (parts == 1 || n < 2 * align) {
    body(0L, n);
    return;
  }
  scope->run([&](int i) {
    const auto [b, e] = detail::split_range(n, align, parts, i);
    if (b < e) body(b, e);
  });
}

template <typename F0, typename F1>
void parallel_ranges2(long n_first, F0&& first, long n_second, F1&& second, long align) {
  ScopedThreads* scope = detail::current_scope();
  const int threads = scope ? scope->threads() : 1;
  if (threads == 1) {
    first(0L, n_first);
    second(0L, n_second);
    return;
  }
  const int p0 = threads / 2, p1 = threads - p0;
  scope->run([&](int i) {
    if (i < p0) {
      const auto [b, e] = detail::split_range(n_first, align, p0, i);
      if (b < e) first(b, e);
    } else {
      const auto [b, e] = detail::split_range(n_second, align, p1, i - p0);
      if (b < e) second(b, e);
    }
  });
}

}  // namespace handretarget
