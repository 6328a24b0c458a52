// Default run-time options of the sanitizer runtimes, linked into every executable of a
// DDC_SANITIZE build (cmake/DdcSanitize.cmake). The runtimes call these weak hooks at start-up;
// options in ASAN_OPTIONS / UBSAN_OPTIONS / LSAN_OPTIONS / TSAN_OPTIONS are applied after them.

#ifndef DDC_SANITIZER_SUPPRESSIONS_DIR
#error "DDC_SANITIZER_SUPPRESSIONS_DIR must name the directory of the suppression files"
#endif

// NOLINTBEGIN(bugprone-reserved-identifier): the names are the runtimes' interface.
extern "C" {

/// ASan: stop at the first error (the default) and check for leaks at exit.
///
/// new_delete_type_mismatch=0: Debian's Fast DDS 2.9.1 frees every data reader's statistics
/// part (a 64-byte StatisticsReaderImpl, allocated in libfastrtps) through a sized delete of
/// 56 bytes in RTPSReader::~RTPSReader (libfastrtps too: its headers size the member without
/// the statistics build flag), so every process that deletes a reader aborted there. Allocation
/// and release are both inside the library, glibc's free ignores the size, and ASan's
/// suppressions cannot name this check, so it is off. Our code keeps the compile-time guard
/// against the usual cause (-Wnon-virtual-dtor and -Wdelete-non-virtual-dtor under -Werror).
const char* __asan_default_options() {
  return "detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1:"
         "new_delete_type_mismatch=0";
}

/// LSan: leaks inside the uninstrumented Fast DDS library are suppressed, with a reason each.
const char* __lsan_default_options() { return "suppressions=" DDC_SANITIZER_SUPPRESSIONS_DIR "/lsan.supp"; }

/// UBSan: a stack for every report (the build makes every report fatal).
const char* __ubsan_default_options() { return "print_stacktrace=1:halt_on_error=1"; }

/// TSan: every report is printed and the process exits with status 66 at the end, so a test
/// with a race fails; reports inside Fast DDS's own threads are suppressed (tsan.supp).
const char* __tsan_default_options() {
  return "suppressions=" DDC_SANITIZER_SUPPRESSIONS_DIR "/tsan.supp:second_deadlock_stack=1:history_size=4";
}

}  // extern "C"
// NOLINTEND(bugprone-reserved-identifier)

#if defined(__SANITIZE_THREAD__)
// GCC 12's TSan runtime intercepts pthread_mutex_timedlock but not pthread_mutex_clocklock
// (glibc 2.30+), which std::timed_mutex::try_lock_until / try_lock_for call for steady-clock
// deadlines. Fast DDS 2.9.1 takes its participant, writer, reader and history mutexes that way
// (its TimedMutex / RecursiveTimedMutex with a max blocking time), so TSan missed those
// acquisitions and saw only the releases: an "unlock of an unlocked mutex" in every process,
// lock-order reports built on a wrong set of held locks, and no happens-before edge through
// those mutexes (https://github.com/google/sanitizers/issues/1620). The executable's
// definition interposes glibc's for every library; it tells TSan about the acquisition and
// calls glibc's. A lock with a deadline gives up instead of deadlocking, so it is annotated as
// a try-lock (held once taken, but no lock-order edge), as TSan models pthread_mutex_timedlock.
#include <cerrno>
#include <ctime>

#include <dlfcn.h>
#include <pthread.h>
#include <sanitizer/tsan_interface.h>

extern "C" int pthread_mutex_clocklock(pthread_mutex_t* __restrict mutex, clockid_t clock,
                                       const struct timespec* __restrict deadline) noexcept {
  using Real = int (*)(pthread_mutex_t*, clockid_t, const struct timespec*);
  // RTLD_NEXT from the executable: glibc's definition (the TSan runtime has none).
  static const Real real = reinterpret_cast<Real>(dlsym(RTLD_NEXT, "pthread_mutex_clocklock"));
  if (real == nullptr) return ENOSYS;
  __tsan_mutex_pre_lock(mutex, __tsan_mutex_try_lock);
  const int result = real(mutex, clock, deadline);
  const bool locked = result == 0 || result == EOWNERDEAD;
  __tsan_mutex_post_lock(mutex, __tsan_mutex_try_lock | (locked ? 0U : __tsan_mutex_try_lock_failed), 0);
  return result;
}
#endif  // __SANITIZE_THREAD__
