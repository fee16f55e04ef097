#pragma once
// LeakSanitizer's check run early, by a program's main, in builds with AddressSanitizer.

#if defined(__SANITIZE_ADDRESS__)
#define THEAD_HAVE_LEAK_CHECK 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define THEAD_HAVE_LEAK_CHECK 1
#endif
#endif
#ifdef THEAD_HAVE_LEAK_CHECK
#include <sanitizer/lsan_interface.h>
#endif

namespace thead::core {

/// Under AddressSanitizer: runs LeakSanitizer's check now (a leak ends the process with
/// LeakSanitizer's report) and none at exit. A main calls it as its work ends, while library
/// worker threads (the OpenGL driver's, log4cplus') still wait idle: at exit the driver's exit
/// handler stops its threads while LeakSanitizer's tracer walks them, and the tracer crashed
/// ("Tracer caught signal 11", docs/reliability.md). What main still holds is reachable, so
/// only main's own locals go unchecked. A no-op in other builds.
inline void checkLeaksNow() {
#ifdef THEAD_HAVE_LEAK_CHECK
  __lsan_do_leak_check();
#endif
}

}  // namespace thead::core
