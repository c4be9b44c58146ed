// Happens-before annotations for ThreadSanitizer builds (scripts/tsan,
// docs/sanitizers.md); no-ops in every other build.
//
// gRPC is Debian's library, not built with TSan, so TSan does not see the
// ordering gRPC itself guarantees between starting an operation on a call and
// the reaction that reports it (StartWrite -> OnWriteDone, Finish and
// StartWriteAndFinish -> OnDone). Where our code relies on it (a message
// handed to gRPC is written again, or freed, after the reaction) it says so:
//
//   MUGL_TSAN_RELEASE(&m);           // our writes to m happen before ...
//   MUGL_TSAN_IGNORE_READS_BEGIN();  // (gRPC serializes m in StartWrite)
//   StartWrite(&m);
//   MUGL_TSAN_IGNORE_READS_END();
//   ...
//   OnWriteDone: MUGL_TSAN_ACQUIRE(&m);  // ... what follows the reaction
//
// Only the serialization's reads go unchecked; our writes to m on any thread
// are still checked against each other, so two writers at once are reported.
#ifndef MUGL_SERVER_CORE_TSAN_ANNOTATIONS_H_
#define MUGL_SERVER_CORE_TSAN_ANNOTATIONS_H_

#if defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define MUGL_TSAN_ANNOTATIONS 1
#endif
#endif
#if !defined(MUGL_TSAN_ANNOTATIONS) && defined(__SANITIZE_THREAD__)
#define MUGL_TSAN_ANNOTATIONS 1
#endif

#ifdef MUGL_TSAN_ANNOTATIONS
#include <sanitizer/tsan_interface.h>
// Defined by TSan's runtime (its dynamic annotations).
extern "C" void AnnotateIgnoreReadsBegin(const char* file, int line);
extern "C" void AnnotateIgnoreReadsEnd(const char* file, int line);
#define MUGL_TSAN_RELEASE(address) __tsan_release(static_cast<void*>(address))
#define MUGL_TSAN_ACQUIRE(address) __tsan_acquire(static_cast<void*>(address))
#define MUGL_TSAN_IGNORE_READS_BEGIN() \
  AnnotateIgnoreReadsBegin(__FILE__, __LINE__)
#define MUGL_TSAN_IGNORE_READS_END() AnnotateIgnoreReadsEnd(__FILE__, __LINE__)
#else
#define MUGL_TSAN_RELEASE(address) static_cast<void>(0)
#define MUGL_TSAN_ACQUIRE(address) static_cast<void>(0)
#define MUGL_TSAN_IGNORE_READS_BEGIN() static_cast<void>(0)
#define MUGL_TSAN_IGNORE_READS_END() static_cast<void>(0)
#endif

#endif  // MUGL_SERVER_CORE_TSAN_ANNOTATIONS_H_
