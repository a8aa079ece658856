// The pause a spin-wait issues between polls (core's thread pool and the data-parallel step's
// barrier): on x86 it tells the core a spin is running, which frees the sibling hyper-thread and
// avoids the memory-order flush when the wait ends.
#pragma once

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace handretarget::detail {

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
#endif
}

}  // namespace handretarget::detail
