// Whether this test program is built with a sanitizer (ASan, TSan, MSan): such builds reserve
// terabytes of shadow address space, exit slowly (LeakSanitizer's scan) and need descriptors of
// their own, so a few tests adapt to them.
#pragma once

namespace handretarget::testing {

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
inline constexpr bool kSanitizerBuild = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
inline constexpr bool kSanitizerBuild = true;
#else
inline constexpr bool kSanitizerBuild = false;
#endif
#else
inline constexpr bool kSanitizerBuild = false;
#endif

}  // namespace handretarget::testing
