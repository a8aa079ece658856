#include "core/cpu/dispatch.h"

#include <atomic>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <new>

#include <Eigen/Core>

#if defined(HANDRETARGET_X86_VARIANTS) && (defined(__GNUC__) || defined(__clang__))
#include <cpuid.h>
#endif

#include "handretarget/core/errors.h"

#ifdef _WIN32
#ifndef WIN32_LEAN_AND_MEAN
#define WIN32_LEAN_AND_MEAN
#endif
#ifndef NOMINMAX
#define NOMINMAX
#endif
#include <windows.h>
#endif

namespace handretarget::cpu {

#if !defined(HANDRETARGET_X86_VARIANTS)
// Not an x86-64 build: only the baseline variant (the target's default flags) is compiled.
const KernelTable* kernels_avx2() { return nullptr; }
const KernelTable* kernels_avx512() { return nullptr; }
#endif

namespace {

constexpr const char* kEnv = "HANDRETARGET_CPU";

#if defined(HANDRETARGET_X86_VARIANTS) && (defined(__GNUC__) || defined(__clang__))
// F16C from CPUID leaf 1 (ECX bit 29): clang's __builtin_cpu_supports does not know "f16c".
bool cpu_has_f16c() {
  unsigned eax = 0, ebx = 0, ecx = 0, edx = 0;
  return __get_cpuid(1, &eax, &ebx, &ecx, &edx) != 0 && (ecx & (1u << 29)) != 0;
}
#endif

const KernelTable* table_of(Variant v) {
  switch (v) {
    case Variant::baseline: return kernels_baseline();
    case Variant::avx2: return kernels_avx2();
    case Variant::avx512: return kernels_avx512();
  }
  return nullptr;
}

bool cpu_has(Variant v) {
#if defined(HANDRETARGET_X86_VARIANTS) && (defined(__GNUC__) || defined(__clang__))
  // The features the -march levels of kernels_variant.cpp's objects assume that the compiler may
  // use in these loops; __builtin_cpu_supports also checks that the OS saves the AVX registers.
  __builtin_cpu_init();
  const bool v3 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") &&
                  __builtin_cpu_supports("bmi") && __builtin_cpu_supports("bmi2") && cpu_has_f16c();
  switch (v) {
    case Variant::baseline: return true;
    case Variant::avx2: return v3;
    case Variant::avx512:
      return v3 && __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
             __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl") &&
             __builtin_cpu_supports("avx512cd");
  }
  return false;
#else
  return v == Variant::baseline;
#endif
}

std::string list_of(const std::vector<Variant>& vs) {
  std::string s;
  for (Variant v : vs) {
    if (!s.empty()) s += ", ";
    s += name(v);
  }
  return s;
}
std::string supported_list() { return list_of(supported_variants()); }

struct State {
  std::atomic<const KernelTable*> table{nullptr};
  Variant variant = Variant::baseline;
  bool forced = false;
};
State g_state;
std::mutex g_select_mutex;

void select_locked() {
  if (g_state.table.load(std::memory_order_acquire) != nullptr) return;
  const char* env = std::getenv(kEnv);
  const Variant chosen = choose_variant(env, supported_variants());
  g_state.variant = chosen;
  g_state.forced = env != nullptr && *env != '\0';
  g_state.table.store(table_of(chosen), std::memory_order_release);
}

const KernelTable& selected() {
  const KernelTable* t = g_state.table.load(std::memory_order_acquire);
  if (t != nullptr) return *t;
  std::lock_guard<std::mutex> lock(g_select_mutex);
  select_locked();
  return *g_state.table.load(std::memory_order_acquire);
}

// The GEMM's packing buffer: 64-byte aligned floats per thread, grown on demand, freed when the
// thread ends.
struct Workspace {
  float* data = nullptr;
  long size = 0;
  float* get(long n) {
    if (n > size) {
      release();
      data = static_cast<float*>(
          ::operator new[](static_cast<std::size_t>(n) * sizeof(float), std::align_val_t{64}));
      size = n;
    }
    return data;
  }
  void release() {
    if (data != nullptr) ::operator delete[](data, std::align_val_t{64});
    data = nullptr;
    size = 0;
  }
};

#ifdef _WIN32
// Not a thread_local with a destructor: MinGW's thread_local storage (emutls) is freed when a
// thread ends *before* the destructors of its thread_local objects run (both are winpthreads key
// destructors, and emutls' key is created first), so such a destructor reads freed memory; under
// Wine every multi-threaded training run crashed in it, in _aligned_free, most of the time.
// Fiber-local storage's callback runs at thread exit on its own.
void NTAPI free_workspace(void* p) {
  auto* w = static_cast<Workspace*>(p);
  if (w == nullptr) return;
  w->release();
  delete w;
}
Workspace& this_thread_workspace() {
  static const DWORD index = ::FlsAlloc(free_workspace);
  if (index == FLS_OUT_OF_INDEXES) throw std::bad_alloc();
  auto* w = static_cast<Workspace*>(::FlsGetValue(index));
  if (w == nullptr) {
    auto owned = std::make_unique<Workspace>();
    if (!::FlsSetValue(index, owned.get())) throw std::bad_alloc();
    w = owned.release();
  }
  return *w;
}
#else
struct ThreadWorkspace {
  Workspace w;
  ~ThreadWorkspace() { w.release(); }
};
thread_local ThreadWorkspace t_work;
Workspace& this_thread_workspace() { return t_work.w; }
#endif

}  // namespace

const char* name(Variant v) {
  switch (v) {
    case Variant::baseline: return "baseline";
    case Variant::avx2: return "avx2";
    case Variant::avx512: return "avx512";
  }
  return "?";
}

Variant choose_variant(const char* env_value, const std::vector<Variant>& supported) {
  if (supported.empty()) throw ConfigError("no CPU variant is supported (internal error)");
  if (env_value == nullptr || *env_value == '\0') return supported.back();  // the widest
  const std::string want(env_value);
  const std::string prefix = std::string(kEnv) + "=" + want + ": ";
  Variant v;
  if (want == "baseline") v = Variant::baseline;
  else if (want == "avx2") v = Variant::avx2;
  else if (want == "avx512") v = Variant::avx512;
  else
    throw ConfigError(prefix + "unknown CPU variant; accepted: baseline, avx2, avx512 (this CPU: " +
                      list_of(supported) + ")");
  for (Variant s : supported)
    if (s == v) return v;
  throw ConfigError(prefix + "this CPU (or build) cannot run it; it runs " + list_of(supported) +
                    "; unset " + kEnv + " to pick the widest");
}

bool supported(Variant v) { return table_of(v) != nullptr && cpu_has(v); }

std::vector<Variant> supported_variants() {
  std::vector<Variant> out;
  for (Variant v : {Variant::baseline, Variant::avx2, Variant::avx512})
    if (supported(v)) out.push_back(v);
  return out;
}

Variant active() {
  selected();
  std::lock_guard<std::mutex> lock(g_select_mutex);
  return g_state.variant;
}

std::string describe() {
  selected();
  std::lock_guard<std::mutex> lock(g_select_mutex);
  return std::string(name(g_state.variant)) + (g_state.forced ? " (" + std::string(kEnv) + ")" : "");
}

const KernelTable& kernels() { return selected(); }

const KernelTable& kernels(Variant v) {
  if (!supported(v))
    throw ConfigError(std::string("CPU variant ") + name(v) + " is not supported here; supported: " +
                      supported_list());
  return *table_of(v);
}

ScopedVariant::ScopedVariant(Variant v) : previous_(active()) {
  const KernelTable& t = kernels(v);
  std::lock_guard<std::mutex> lock(g_select_mutex);
  g_state.variant = v;
  g_state.table.store(&t, std::memory_order_release);
}

ScopedVariant::~ScopedVariant() {
  std::lock_guard<std::mutex> lock(g_select_mutex);
  g_state.variant = previous_;
  g_state.table.store(table_of(previous_), std::memory_order_release);
}

namespace {

using RowMajor = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using ConstView = Eigen::Map<const RowMajor, 0, Eigen::OuterStride<>>;
using View = Eigen::Map<RowMajor, 0, Eigen::OuterStride<>>;

template <typename A, typename B>
void eigen_product(const A& a, const B& b, View& c, bool accumulate) {
  if (accumulate) {
    c.noalias() += a * b;
  } else {
    c.noalias() = a * b;
  }
}

// The baseline variant's product: Eigen's, in this (generic) translation unit.
void eigen_gemm(bool trans_a, bool trans_b, long m, long n, long k, const float* a, long lda,
                const float* b, long ldb, float* c, long ldc, bool accumulate) {
  View cv(c, m, n, Eigen::OuterStride<>(ldc));
  const ConstView av(a, trans_a ? k : m, trans_a ? m : k, Eigen::OuterStride<>(lda));
  const ConstView bv(b, trans_b ? n : k, trans_b ? k : n, Eigen::OuterStride<>(ldb));
  if (!trans_a && !trans_b) eigen_product(av, bv, cv, accumulate);
  else if (!trans_a) eigen_product(av, bv.transpose(), cv, accumulate);
  else if (!trans_b) eigen_product(av.transpose(), bv, cv, accumulate);
  else eigen_product(av.transpose(), bv.transpose(), cv, accumulate);
}

}  // namespace

void gemm(const KernelTable& t, bool trans_a, bool trans_b, long m, long n, long k,
          const float* a, long lda, const float* b, long ldb, float* c, long ldc,
          bool accumulate) {
  if (t.gemm == nullptr) {
    eigen_gemm(trans_a, trans_b, m, n, k, a, lda, b, ldb, c, ldc, accumulate);
    return;
  }
  float* work = this_thread_workspace().get(t.gemm_work_floats(m, n, k));
  t.gemm(trans_a, trans_b, m, n, k, a, lda, b, ldb, c, ldc, accumulate, work);
}

void gemm(bool trans_a, bool trans_b, long m, long n, long k, const float* a, long lda,
          const float* b, long ldb, float* c, long ldc, bool accumulate) {
  gemm(kernels(), trans_a, trans_b, m, n, k, a, lda, b, ldb, c, ldc, accumulate);
}

}  // namespace handretarget::cpu
