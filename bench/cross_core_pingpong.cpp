// The cost of moving freshly written data between the two cores (docs/performance.md, "FCNN
// training"): thread A writes a buffer, thread B reads it and writes it back, in turns. Prints
// microseconds per pass on one thread, per pass when the two threads alternate, and the extra
// nanoseconds per 64-byte line that the alternation costs.
//
//   g++ -O3 -ffast-math -march=native -pthread -o cross_core_pingpong bench/cross_core_pingpong.cpp
//   ./cross_core_pingpong KB      # KB: buffer size in KiB (default 128)
// Not part of the CMake build; Linux or any POSIX threads platform.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <vector>

std::atomic<int> turn{0};

int main(int argc, char** argv) {
  const size_t kb = argc > 1 ? atoi(argv[1]) : 128, n = kb * 1024 / 4;
  const int iters = 2000;
  std::vector<float> buf(n, 1.0f);
  auto touch = [&](float add) {
    float s = 0;
    for (size_t i = 0; i < n; ++i) {
      s += buf[i];
      buf[i] = buf[i] * 0.5f + add;
    }
    return s;
  };
  volatile float sink = 0;
  // one thread
  auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < 2 * iters; ++i) sink = sink + touch(1.0f);
  double one = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count() / (2 * iters);
  // two threads alternating
  std::thread b([&] {
    for (int i = 0; i < iters; ++i) {
      while (turn.load(std::memory_order_acquire) != 1) {
      }
      sink = sink + touch(2.0f);
      turn.store(0, std::memory_order_release);
    }
  });
  t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < iters; ++i) {
    while (turn.load(std::memory_order_acquire) != 0) {
    }
    sink = sink + touch(1.0f);
    turn.store(1, std::memory_order_release);
  }
  while (turn.load() != 0) {
  }
  double two = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count() / (2 * iters);
  b.join();
  const double lines = n * 4 / 64.0;
  std::printf("%zu KB: one thread %.1f us per pass, alternating threads %.1f us per pass; extra %.1f ns per line\n",
              kb, one / 1e3, two / 1e3, (two - one) / lines);
}
