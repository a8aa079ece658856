#include "handretarget/core/parallel.h"

namespace handretarget {

namespace {
thread_local ScopedThreads* t_scope = nullptr;
// Spin this many polls before sleeping: a training step issues parts every few microseconds,
// far less than a futex wake-up costs, while an idle scope must not burn a core.
constexpr int kSpins = 20000;
}  // namespace

ScopedThreads* detail::current_scope() { return t_scope; }
int current_threads() { return t_scope ? t_scope->threads() : 1; }

ScopedThreads::ScopedThreads(int threads) : previous_(t_scope) {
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

void ScopedThreads::run_parts(void (*fn)(void*, int), void* ctx) {
  if (workers_.empty()) {
    fn(ctx, 0);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    fn_ = fn;
    ctx_ = ctx;
    pending_.store(static_cast<int>(workers_.size()));
    generation_.fetch_add(1, std::memory_order_release);
  }
  wake_.notify_all();
  // Part 0 runs here with no scope, so an op it calls runs inline instead of re-entering.
  t_scope = nullptr;
  fn(ctx, 0);
  t_scope = this;
  for (int spin = 0; pending_.load(std::memory_order_acquire) != 0; ++spin) {
    if (spin > kSpins) std::this_thread::yield();
  }
}

void ScopedThreads::worker(int index) {
  unsigned seen = 0;
  for (;;) {
    int spin = 0;
    while (generation_.load(std::memory_order_acquire) == seen && spin < kSpins) ++spin;
    if (generation_.load(std::memory_order_acquire) == seen) {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return generation_.load() != seen; });
    }
    seen = generation_.load(std::memory_order_acquire);
    if (stop_.load()) return;
    fn_(ctx_, index);
    pending_.fetch_sub(1, std::memory_order_acq_rel);
  }
}

}  // namespace handretarget
