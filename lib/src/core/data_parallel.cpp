#include "handretarget/core/data_parallel.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "core/cpu_relax.h"
#include "handretarget/core/errors.h"
#include "handretarget/core/ops/elementwise.h"
#include "handretarget/core/parallel.h"
#include "handretarget/core/random.h"

namespace handretarget {

namespace {

// Thrown in a shard that waits for one that has failed; the failed shard's exception is the one
// run() rethrows.
struct ShardAborted {};

// A reusable spinning barrier for the shards of one step. Every shard has a thread of its own
// (ScopedThreads::run_team), so a spin waits only for a thread that is running or preempted; it
// yields after a while so that a preempted one gets the core back.
class Barrier {
 public:
  void reset(int count) {
    count_ = count;
    arrived_.store(0, std::memory_order_relaxed);
  }
  void wait(const std::atomic<bool>& abort) {
    const unsigned phase = phase_.load(std::memory_order_acquire);
    if (arrived_.fetch_add(1, std::memory_order_acq_rel) + 1 == count_) {
      arrived_.store(0, std::memory_order_relaxed);
      phase_.store(phase + 1, std::memory_order_release);
      return;
    }
    for (int spin = 0; phase_.load(std::memory_order_acquire) == phase; ++spin) {
      if (abort.load(std::memory_order_relaxed)) throw ShardAborted{};
      if (spin > 2048) {
        std::this_thread::yield();
      } else {
        detail::cpu_relax();
      }
    }
  }

 private:
  int count_ = 1;
  std::atomic<int> arrived_{0};
  std::atomic<unsigned> phase_{0};
};

// A worker shard's gradients of leaves (parameters), in the order they were first written.
struct GradEntry {
  std::shared_ptr<detail::Node> node;  // kept alive until the step has added the gradient in
  Matrix grad;
  bool stale = true;  // nothing written in this step (as detail::Node::grad_stale)
};

struct Shard {
  detail::ShardInfo info;
  detail::StepState* state = nullptr;
  DataParallelStep::ShardLoss const* loss = nullptr;
  // Worker shards only: the gradients of leaves (unique_ptr: redirect_leaf_grad hands out
  // pointers into entries while later ones are added).
  std::vector<std::unique_ptr<GradEntry>> grads;
  std::size_t cursor = 0;  // where the last lookup hit: steps write leaves in the same order
  bool collects_grads = false;
  unsigned gathers = 0;    // shard_all_gather calls in this step
  std::vector<const float*> gathered;
  std::vector<std::pair<const Rng*, int>> draws;  // shard_rng_key calls per generator
  float value = 0.0f;
  std::exception_ptr error;
  bool aborted = false;
};

thread_local Shard* t_shard = nullptr;

}  // namespace

struct detail::StepState {
  std::vector<Shard> shards;
  // Whether the shards exchange anything (BatchNorm): then they must run at once, one per
  // thread (run_team). Steps without exchanges run as claimed parts, so that a worker that has
  // lost its core (a busy machine) delays nothing: the caller then runs the shards in turn.
  // Learnt from the first step (run as a team), which has the graph every step has.
  bool learnt = false;
  bool exchanges = false;
  bool team = true;  // how the current step runs
  Barrier barrier;
  std::atomic<bool> abort{false};
  // Keys drawn in this step: (generator, its k-th draw) -> key.
  struct Key {
    const Rng* rng;
    int occurrence;
    std::uint64_t key;
  };
  std::mutex key_mutex;
  std::vector<Key> keys;
  // shard_all_gather's buffers, two sets used in turn: a shard rewrites set p only after the
  // barrier of its next call, which every shard passes only after reading set p.
  std::vector<std::vector<float>> gather[2];
};

DataParallelStep::DataParallelStep(Mode mode) : mode_(mode), state_(std::make_unique<detail::StepState>()) {}
DataParallelStep::~DataParallelStep() = default;

int DataParallelStep::shards_for(Index rows) const {
  if (mode_ == Mode::kWhole) return 1;
  if (mode_ == Mode::kAuto && state_->learnt && state_->exchanges) return 1;
  const int threads = current_threads();
  return static_cast<int>(std::max<Index>(1, std::min<Index>(threads, rows / kMinShardRows)));
}

namespace {
void run_shard(detail::StepState& st, Shard& sh, const Matrix& x, const Matrix& y) {
  t_shard = &sh;
  try {
    const Index b = sh.info.first, n = sh.info.rows;
    Tensor l = (*sh.loss)(Tensor(Matrix(x.middleRows(b, n))), Tensor(Matrix(y.middleRows(b, n))));
    if (l.rows() != 1 || l.cols() != 1) {
      throw ShapeError("DataParallelStep: the loss is " + l.shape().str() + "; it must be [1,1]");
    }
    // The shard's mean times its share of the rows: the shards' losses add up to the batch's.
    l = scale(l, static_cast<float>(n) / static_cast<float>(sh.info.total));
    sh.value = l.item();
    l.backward();
  } catch (const ShardAborted&) {
    sh.aborted = true;
  } catch (...) {
    sh.error = std::current_exception();
    st.abort.store(true, std::memory_order_relaxed);
  }
  t_shard = nullptr;
}
}  // namespace

float DataParallelStep::run(const Matrix& x, const Matrix& y, const ShardLoss& loss) {
  if (x.rows() != y.rows()) {
    throw ShapeError("DataParallelStep: " + std::to_string(x.rows()) + " input rows but " +
                     std::to_string(y.rows()) + " target rows");
  }
  const int count = shards_for(x.rows());
  if (count == 1) {
    Tensor l = loss(Tensor(x), Tensor(y));
    const float value = l.item();
    l.backward();
    return value;
  }
  detail::StepState& st = *state_;
  st.shards.resize(static_cast<std::size_t>(count));
  st.barrier.reset(count);
  st.abort.store(false, std::memory_order_relaxed);
  st.keys.clear();
  for (auto& g : st.gather) g.resize(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    Shard& sh = st.shards[static_cast<std::size_t>(i)];
    const auto [b, e] = detail::split_range(x.rows(), 1, count, i);
    sh.info = {i, count, b, e - b, x.rows()};
    sh.state = &st;
    sh.loss = &loss;
    // Shard 0 writes the parameters' own gradients; the others collect theirs, added in below.
    sh.collects_grads = i > 0;
    for (auto& g : sh.grads) g->stale = true;
    sh.cursor = 0;
    sh.gathers = 0;
    sh.draws.clear();
    sh.value = 0.0f;
    sh.error = nullptr;
    sh.aborted = false;
  }
  st.team = !st.learnt || st.exchanges;
  auto part = [&](int i) {
    if (i < count) run_shard(st, st.shards[static_cast<std::size_t>(i)], x, y);
  };
  if (st.team) {
    detail::current_scope()->run_team(part);
  } else {
    detail::current_scope()->run(part);
  }
  for (Shard& sh : st.shards) {
    if (sh.error) std::rethrow_exception(sh.error);
  }
  if (!st.learnt) {
    st.learnt = true;
    for (const Shard& sh : st.shards) st.exchanges = st.exchanges || sh.gathers > 0;
  }
  // The worker shards' gradients, added in shard order (deterministic for a thread count).
  for (Shard& sh : st.shards) {
    for (auto& e : sh.grads) {
      if (e->stale) continue;
      detail::Node& n = *e->node;
      if (n.grad.size() != 0 && !n.grad_stale) {
        n.grad.noalias() += e->grad;
      } else {
        n.grad = e->grad;
        n.grad_stale = false;
      }
    }
    // Leaves that only this step still holds (a tensor made inside the loss) are let go.
    std::erase_if(sh.grads, [](const std::unique_ptr<GradEntry>& e) { return e->node.use_count() == 1; });
  }
  float value = 0.0f;
  for (const Shard& sh : st.shards) value += sh.value;
  return value;
}

namespace detail {

void redirect_leaf_grad(const std::shared_ptr<Node>& n, Matrix** grad, bool** stale) {
  Shard* sh = t_shard;
  if (sh == nullptr || !sh->collects_grads) return;
  auto& grads = sh->grads;
  GradEntry* hit = nullptr;
  for (std::size_t k = 0; k < grads.size() && hit == nullptr; ++k) {
    const std::size_t at = (sh->cursor + k) % grads.size();
    if (grads[at]->node.get() == n.get()) {
      hit = grads[at].get();
      sh->cursor = at + 1;
    }
  }
  if (hit == nullptr) {
    grads.push_back(std::make_unique<GradEntry>());
    hit = grads.back().get();
    hit->node = n;
    sh->cursor = grads.size();
  }
  *grad = &hit->grad;
  *stale = &hit->stale;
}

const ShardInfo* current_shard() { return t_shard != nullptr ? &t_shard->info : nullptr; }

std::uint64_t shard_rng_key(Rng& rng) {
  Shard* sh = t_shard;
  if (sh == nullptr) return rng.next_u64();
  int occurrence = 0;
  for (auto& [r, k] : sh->draws) {
    if (r == &rng) occurrence = ++k;
  }
  if (occurrence == 0) {
    sh->draws.emplace_back(&rng, 1);
    occurrence = 1;
  }
  detail::StepState& st = *sh->state;
  std::lock_guard<std::mutex> lock(st.key_mutex);
  for (const auto& k : st.keys) {
    if (k.rng == &rng && k.occurrence == occurrence) return k.key;
  }
  // The first shard here draws; a generator's k-th key is drawn after its (k-1)-th, whichever
  // shard draws it, so the generator gives the keys a whole-batch step would.
  const std::uint64_t key = rng.next_u64();
  st.keys.push_back({&rng, occurrence, key});
  return key;
}

const float* const* shard_all_gather(const float* mine, long n) {
  Shard* sh = t_shard;
  if (sh == nullptr) throw ShapeError("shard_all_gather: called outside a data-parallel shard");
  detail::StepState& st = *sh->state;
  if (!st.team) {
    // A graph whose first step exchanged nothing did now: its shards may be running in turn on
    // one thread, where waiting for the other would never end.
    throw std::logic_error("shard_all_gather: a step exchanged between shards but its first step did not; "
                           "a DataParallelStep serves one model (make a new one for another)");
  }
  auto& set = st.gather[sh->gathers++ % 2];
  set[static_cast<std::size_t>(sh->info.index)].assign(mine, mine + n);
  st.barrier.wait(st.abort);
  sh->gathered.resize(set.size());
  for (std::size_t i = 0; i < set.size(); ++i) {
    if (static_cast<long>(set[i].size()) != n) {
      throw ShapeError("shard_all_gather: shard " + std::to_string(i) + " passed " +
                       std::to_string(set[i].size()) + " floats, this one " + std::to_string(n));
    }
    sh->gathered[i] = set[i].data();
  }
  return sh->gathered.data();
}

}  // namespace detail

}  // namespace handretarget
