// Steady-state prediction allocates nothing. This translation unit replaces the global operator
// new (and, on glibc without sanitizers, malloc/calloc/realloc, which Eigen uses) with counting
// versions; counting is armed only on the measuring thread, inside a scope.
#include <cstdlib>
#include <limits>
#include <new>
#ifdef _WIN32
#include <malloc.h>
#endif

// MinGW's GCC inlines these operator deletes into library code whose operator new it cannot see
// and calls the pair mismatched; it is matched by construction (malloc/free, _aligned_*).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
#include <vector>

#include <catch2/catch.hpp>

#include "handretarget/data/encoding.h"
#include "handretarget/models/model.h"
#include "handretarget/rig/rig.h"
#include "handretarget/serve/predictor.h"
#include "handretarget/serve/protocol.h"
#include "serve/serve_test_util.h"
#include "support/sanitizer.h"

namespace {

thread_local bool t_counting = false;
thread_local long t_allocations = 0;

void note_allocation() {
  if (t_counting) ++t_allocations;
}

// Counts this thread's allocations between construction and count().
class AllocationCounter {
 public:
  AllocationCounter() {
    t_allocations = 0;
    t_counting = true;
  }
  ~AllocationCounter() { t_counting = false; }
  long count() const { return t_allocations; }
};

#ifdef _WIN32
// The Microsoft C runtime has no aligned_alloc; its aligned blocks need their own free.
void* aligned_block(std::size_t al, std::size_t n) { return _aligned_malloc(n, al); }
void free_aligned(void* p) { _aligned_free(p); }
#else
void* aligned_block(std::size_t al, std::size_t n) { return std::aligned_alloc(al, (n + al - 1) / al * al); }
void free_aligned(void* p) { std::free(p); }
#endif

}  // namespace

void* operator new(std::size_t n) {
  note_allocation();
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return ::operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  note_allocation();
  return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return ::operator new(n, t); }
void* operator new(std::size_t n, std::align_val_t a) {
  note_allocation();
  const std::size_t al = static_cast<std::size_t>(a);
  if (void* p = aligned_block(al, n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n, std::align_val_t a) { return ::operator new(n, a); }
namespace {
// Every replacement delete frees through these, never inlined: inlined, GCC 12 sees free()
// applied to what a (replaced) operator new returned and warns -Wmismatched-new-delete,
// although both sides of the pair are ours.
[[gnu::noinline]] void release(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void release_aligned(void* p) noexcept { free_aligned(p); }
}  // namespace
void operator delete(void* p) noexcept { release(p); }
void operator delete[](void* p) noexcept { release(p); }
void operator delete(void* p, std::size_t) noexcept { release(p); }
void operator delete[](void* p, std::size_t) noexcept { release(p); }
void operator delete(void* p, std::align_val_t) noexcept { release_aligned(p); }
void operator delete[](void* p, std::align_val_t) noexcept { release_aligned(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { release_aligned(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { release_aligned(p); }

#if defined(__GLIBC__) && !defined(HANDRETARGET_TEST_SANITIZER_BUILD)
// Eigen's dynamic matrices call malloc directly. glibc lets a program interpose malloc; these
// forward to glibc's own allocator, so glibc's free stays correct for every block.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* malloc(std::size_t n) {
  note_allocation();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t m) {
  note_allocation();
  return __libc_calloc(n, m);
}
void* realloc(void* p, std::size_t n) {
  note_allocation();
  return __libc_realloc(p, n);
}
}
constexpr bool kCountsMalloc = true;
#else
constexpr bool kCountsMalloc = false;
#endif

using namespace handretarget;

namespace {

// y = W x + b written by hand: an InferencePlan that allocates nothing, so the test can show
// that the rest of the prediction path (history, scaler, decode, codec) allocates nothing too,
// whatever compile_inference returns today.
class StubPlan : public InferencePlan {
 public:
  StubPlan(Index in, Index out) : in_(in), out_(out), w_(static_cast<std::size_t>(in * out)) {
    for (std::size_t i = 0; i < w_.size(); ++i) w_[i] = 0.01f * static_cast<float>(i % 17) - 0.08f;
  }
  Index input_size() const override { return in_; }
  Index output_size() const override { return out_; }
  std::unique_ptr<Workspace> make_workspace() const override { return std::make_unique<Workspace>(); }
  void run(const float* x, float* y, Workspace&) const override {
    for (Index o = 0; o < out_; ++o) {
      float acc = 0.1f;
      for (Index i = 0; i < in_; ++i) acc += w_[static_cast<std::size_t>(o * in_ + i)] * x[i];
      y[o] = acc;
    }
  }

 private:
  Index in_, out_;
  std::vector<float> w_;
};

// StubPlan whose every other reply is NaN: the predictor's replacement path must not allocate.
class NanEveryOtherPlan : public StubPlan {
 public:
  using StubPlan::StubPlan;
  void run(const float* x, float* y, Workspace& ws) const override {
    StubPlan::run(x, y, ws);
    if ((calls_++ & 1) != 0) y[0] = std::numeric_limits<float>::quiet_NaN();
  }

 private:
  mutable long calls_ = 0;  // one thread only
};

// The server's per-request work without the sockets: assemble, sanitise, predict, encode.
long server_path_allocations(Predictor& p, int frames) {
  Predictor::Stream s = p.make_stream();
  FrameAssembler assembler;
  InputSanitizer sanitizer;
  std::vector<float> angles(static_cast<std::size_t>(p.n_angles()));
  std::vector<std::byte> wire(16 * 8), reply(reply_bytes(p.n_angles()));
  for (int i = 0; i < 8; ++i) encode_request({0.1f * i, 0.5f, 2.0f, -1.0f}, wire.data() + 16 * i);
  // Warm-up: the first call may set up lazily (e.g. thread-local scratch in the plan).
  for (int i = 0; i < 4; ++i) {
    RequestInputs in{0.5f, 0.5f, 0.5f, 0.5f};
    s.predict(in.data(), angles.data());
  }
  AllocationCounter counter;
  for (int f = 0; f < frames; ++f) {
    assembler.feed({wire.data() + (f % 8) * 16, 16});
    RequestInputs in;
    while (assembler.next(in)) {
      sanitizer.apply(in);
      s.predict(in.data(), angles.data());
      encode_reply(angles, reply.data());
    }
  }
  return counter.count();
}

}  // namespace

TEST_CASE("steady-state prediction performs no heap allocation", "[serve][predictor][alloc]") {
  {
    AllocationCounter self_check;
    std::vector<float> v(100);
    REQUIRE(self_check.count() >= 1);  // the counter itself works
  }
  const int context = GENERATE(1, 3);
  CAPTURE(context);
  TrainedModel m = load_trained_model(test::small_fcnn_file(context));
  const Index in = m.model->input_size(), out = m.model->output_size();

  SECTION("the whole path with an allocation-free plan: zero") {
    Predictor p(std::move(m), std::make_unique<StubPlan>(in, out));
    CHECK(server_path_allocations(p, 1000) == 0);
  }
  SECTION("replacing non-finite replies by the last good one: zero") {
    Predictor p(std::move(m), std::make_unique<NanEveryOtherPlan>(in, out));
    CHECK(server_path_allocations(p, 1000) == 0);
    CHECK(p.non_finite_outputs() >= 500);  // the path was taken
  }
  SECTION("with compile_inference's plan: nothing beyond what the plan itself allocates") {
    const std::unique_ptr<InferencePlan> plan = compile_inference(*m.model);
    auto ws = plan->make_workspace();
    std::vector<float> x(static_cast<std::size_t>(in), 0.5f), y(static_cast<std::size_t>(out));
    plan->run(x.data(), y.data(), *ws);
    long plan_allocs = 0;
    {
      AllocationCounter counter;
      for (int i = 0; i < 1000; ++i) plan->run(x.data(), y.data(), *ws);
      plan_allocs = counter.count();
    }
    Predictor p(std::move(m));
    const long total = server_path_allocations(p, 1000);
    CHECK(total == plan_allocs);
    if (plan_allocs > 0) {
      WARN("compile_inference's plan still allocates (" << plan_allocs / 1000.0
                                                        << " per call): the generic fallback");
    }
  }
  if (!kCountsMalloc) WARN("malloc is not counted in this build (sanitizer or non-glibc): only operator new");
}

TEST_CASE("compile_inference's dedicated plans allocate nothing per call", "[serve][inference][alloc]") {
  const auto enc = make_encoding(HandLayout::from_letters("TIM"), {{"name", "euler-sincos"}});
  const char* type = GENERATE("fcnn", "transformer");
  const int context = GENERATE(1, 4);
  CAPTURE(type, context);
  ModelIo io;
  io.context = context;
  io.outputs = enc->n_encoded();
  io.finger_sizes = enc->finger_sizes();
  auto model = make_model({{"type", type}}, io, 1);
  model->eval();
  const std::unique_ptr<InferencePlan> plan = compile_inference(*model);
  auto ws = plan->make_workspace();
  std::vector<float> x(static_cast<std::size_t>(plan->input_size()), 0.5f);
  std::vector<float> y(static_cast<std::size_t>(plan->output_size()));
  plan->run(x.data(), y.data(), *ws);
  AllocationCounter counter;
  for (int i = 0; i < 200; ++i) {
    x[0] = 0.001f * static_cast<float>(i);
    plan->run(x.data(), y.data(), *ws);
  }
  CHECK(counter.count() == 0);
}

TEST_CASE("applying a rig allocates nothing per frame", "[rig][alloc]") {
  for (const std::string& kind : shipped_rig_kinds()) {
    for (HandSide side : {HandSide::kLeft, HandSide::kRight}) {
      const Rig rig = resolve_rig(kind, side, true, "--rig");
      const RigApplier applier(rig, HandLayout::from_letters("TIM"));
      RigPose pose = make_pose(rig);
      std::vector<double> angles(27);
      for (std::size_t i = 0; i < angles.size(); ++i) angles[i] = 11.0 * static_cast<double>(i) - 140.0;
      long allocations = 0;
      {
        AllocationCounter counter;
        for (int frame = 0; frame < 100; ++frame) {
          angles[static_cast<std::size_t>(frame % 27)] += 1.0;
          applier.apply(angles.data(), pose);
        }
        allocations = counter.count();
      }
      INFO(rig.name);
      CHECK(allocations == 0);
    }
  }
}
