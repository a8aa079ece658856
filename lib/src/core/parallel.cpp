#include "handretarget/core/parallel.h"

#include <chrono>

#include "core/cpu_relax.h"
#include "handretarget/core/cpu.h"

namespace handretarget {

namespace {
thread_local ScopedThreads* t_scope = nullptr;
// How long a worker polls for the next part before it sleeps. A training step issues parts
// every 10-100 us with serial work (normalisation, the loss, bookkeeping) between them; a
// worker that has gone to sleep costs a futex wake-up (syscalls on both sides, and the
// hypervisor's) per part, which profiling showed as ~10% of a two-thread FCNN epoch with the
// earlier ~10 us spin. An idle scope still sleeps after this long.
constexpr auto kSpinFor = std::chrono::microseconds(300);

}  // namespace

ScopedThreads* detail::current_scope() { return t_scope; }
int current_threads() { return t_scope ? t_scope->threads() : 1; }

ScopedThreads::ScopedThreads(int threads) : previous_(t_scope) {
  // Select the CPU variant here, on the caller: a HANDRETARGET_CPU error then surfaces as an
  // exception of the code that opened the scope, not inside a worker's part.
  cpu::active();
  for (int i = 1; i < threads; ++i) workers_.emplace_back([this, i] { worker(i); });
  t_scope = this;
}

ScopedThreads::~ScopedThreads() {
  t_scope = previous_;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_.store(true);
    generation_.fetch_add(1);
  }
  wake_.notify_all();
  for (auto& w : workers_) w.join();
}

void ScopedThreads::run_parts(void (*fn)(void*, int), void* ctx, bool team) {
  if (workers_.empty()) {
    fn(ctx, 0);
    return;
  }
  // Publish the call, then open it: done_ is reset before next_, so a worker still leaving the
  // previous call (whose parts were all claimed and finished) can only claim parts of this one,
  // and it reads fn_/ctx_ after its claim (acquire on next_). A team call opens no part to
  // claim (next_ = parts): each worker runs its own part once it sees the call's generation in
  // team_generation_, and the call cannot end before every worker has, so none can miss it.
  {
    std::lock_guard<std::mutex> lock(mutex_);
    fn_ = fn;
    ctx_ = ctx;
    parts_.store(threads(), std::memory_order_relaxed);
    done_.store(team ? 1 : 0, std::memory_order_relaxed);  // a team's part 0 is the caller's
    unsigned generation = generation_.load(std::memory_order_relaxed) + 1;
    if (generation == 0) generation = 1;  // 0 in team_generation_ means "not a team call"
    team_generation_.store(team ? generation : 0, std::memory_order_relaxed);
    next_.store(team ? threads() : 0, std::memory_order_release);
    generation_.store(generation, std::memory_order_release);
  }
  wake_.notify_all();
  // Parts run here with no scope, so an op they call runs inline instead of re-entering.
  t_scope = nullptr;
  if (team) {
    fn(ctx, 0);
  } else {
    run_claimed();
  }
  t_scope = this;
  // Every part is claimed; wait for the ones a worker is still running.
  const int parts = parts_.load(std::memory_order_relaxed);
  for (int spin = 0; done_.load(std::memory_order_acquire) != parts; ++spin) {
    if (spin > 4096) {
      std::this_thread::yield();
    } else {
      detail::cpu_relax();
    }
  }
}

void ScopedThreads::run_claimed() {
  for (;;) {
    const int i = next_.fetch_add(1, std::memory_order_acq_rel);
    if (i >= parts_.load(std::memory_order_relaxed)) return;
    fn_(ctx_, i);
    done_.fetch_add(1, std::memory_order_acq_rel);
  }
}

void ScopedThreads::worker(int index) {
  unsigned seen = 0;
  for (;;) {
    const auto spin_until = std::chrono::steady_clock::now() + kSpinFor;
    for (int spin = 0; generation_.load(std::memory_order_acquire) == seen; ++spin) {
      detail::cpu_relax();
      if ((spin & 63) == 63 && std::chrono::steady_clock::now() > spin_until) break;
    }
    if (generation_.load(std::memory_order_acquire) == seen) {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return generation_.load() != seen; });
    }
    seen = generation_.load(std::memory_order_acquire);
    if (stop_.load()) return;
    if (team_generation_.load(std::memory_order_relaxed) == seen) {
      fn_(ctx_, index);
      done_.fetch_add(1, std::memory_order_acq_rel);
    } else {
      run_claimed();
    }
  }
}

}  // namespace handretarget
