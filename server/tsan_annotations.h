// Happens-before edges stated to ThreadSanitizer where the ordering is guaranteed by a library
// TSan cannot see into (Debian's gRPC, protobuf, Abseil and TBB are not built with
// -fsanitize=thread, so their internal synchronisation is invisible to it).
//
// GEODESIC_TSAN_RELEASE(p) on one thread followed by GEODESIC_TSAN_ACQUIRE(p) on another (same
// address p) makes everything the first thread did before the release happen-before everything
// the second does after the acquire, as a mutex unlock/lock pair would. Use them only at a
// hand-over point the library documents as ordered, and say at each use which guarantee it
// encodes: an annotation states an ordering, it does not create one. Outside a TSan build both
// expand to nothing.
#pragma once

#if defined(__SANITIZE_THREAD__)
#define GEODESIC_TSAN_ANNOTATIONS 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define GEODESIC_TSAN_ANNOTATIONS 1
#endif
#endif

#ifdef GEODESIC_TSAN_ANNOTATIONS
extern "C" void __tsan_acquire(void* address);
extern "C" void __tsan_release(void* address);
#define GEODESIC_TSAN_RELEASE(address) \
  __tsan_release(const_cast<void*>(static_cast<const volatile void*>(address)))
#define GEODESIC_TSAN_ACQUIRE(address) \
  __tsan_acquire(const_cast<void*>(static_cast<const volatile void*>(address)))
#else
// The address is still evaluated (it has no side effects), so a token used only here is used.
#define GEODESIC_TSAN_RELEASE(address) static_cast<void>(address)
#define GEODESIC_TSAN_ACQUIRE(address) static_cast<void>(address)
#endif
