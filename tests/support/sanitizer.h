// Whether this test program is built with a sanitizer (ASan, TSan, MSan): such builds reserve
// terabytes of shadow address space, exit slowly (LeakSanitizer's scan) and need descriptors of
// their own, so a few tests adapt to them.
// HANDRETARGET_TEST_SANITIZER_BUILD is the same for the preprocessor: gcc defines
// __SANITIZE_ADDRESS__, clang only answers __has_feature.
#pragma once

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define HANDRETARGET_TEST_SANITIZER_BUILD 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define HANDRETARGET_TEST_SANITIZER_BUILD 1
#endif
#endif

namespace handretarget::testing {

#ifdef HANDRETARGET_TEST_SANITIZER_BUILD
inline constexpr bool kSanitizerBuild = true;
#else
inline constexpr bool kSanitizerBuild = false;
#endif

}  // namespace handretarget::testing
