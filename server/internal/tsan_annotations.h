// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// tsan_annotations.h: the ordering gRPC's callback API guarantees, stated to
// ThreadSanitizer. gRPC orders a reactor's callbacks (OnWriteDone, OnCancel,
// OnDone) after the calls that caused them (the handler returning the
// reactor, StartWrite, Finish) with locks inside libgrpc; Debian's libgrpc is
// not instrumented, so TSan cannot see them and reports every reactor member
// touched on both sides as a race. The reactor states each hand-off to gRPC
// (HandOffToGrpc, a release) and each callback (CalledBackByGrpc, an acquire)
// on its own address, which restores exactly those edges and no others: a
// race between a callback and one of our own threads (the worker pool, the
// validators) is still reported.
//
// Both are no-ops unless the build is a TSan build (POCKETING_SANITIZE=thread).

#ifndef POCKETING_SERVER_INTERNAL_TSAN_ANNOTATIONS_H_
#define POCKETING_SERVER_INTERNAL_TSAN_ANNOTATIONS_H_

#if defined(__SANITIZE_THREAD__)
#define POCKETING_TSAN_BUILD 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define POCKETING_TSAN_BUILD 1
#endif
#endif

#ifdef POCKETING_TSAN_BUILD
extern "C" void __tsan_acquire(void* addr);
extern "C" void __tsan_release(void* addr);
#endif

namespace pocketing::server::internal {

// HandOffToGrpc marks everything this thread did so far as happening before
// any later CalledBackByGrpc(reactor).
inline void HandOffToGrpc([[maybe_unused]] const void* reactor) {
#ifdef POCKETING_TSAN_BUILD
  __tsan_release(const_cast<void*>(reactor));
#endif
}

// CalledBackByGrpc marks a callback of `reactor` as happening after every
// earlier HandOffToGrpc(reactor).
inline void CalledBackByGrpc([[maybe_unused]] const void* reactor) {
#ifdef POCKETING_TSAN_BUILD
  __tsan_acquire(const_cast<void*>(reactor));
#endif
}

}  // namespace pocketing::server::internal

#endif  // POCKETING_SERVER_INTERNAL_TSAN_ANNOTATIONS_H_
