// Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
//
// fault_injection.h: the job runner's test seam. NOT for callers: a test (and
// only a test) installs a hook that RunPreparedJob calls at fixed points of a
// job, so that a reliability test can make a worker throw exactly where the
// solver would, and check that the job ends INTERNAL with a message and that
// the worker pool keeps its size.
//
// No hook is installed unless a test calls SetSolverFaultHookForTesting, so in
// pocketd and in the client the seam costs one relaxed atomic load per level.

#ifndef POCKETING_SERVER_INTERNAL_FAULT_INJECTION_H_
#define POCKETING_SERVER_INTERNAL_FAULT_INJECTION_H_

#include <cstdint>

namespace pocketing::server {

struct PreparedJob;

namespace internal {

// kBeforeSolve is the `level` a SolverFaultHook gets before the solver
// starts; otherwise `level` is the index of the level about to be emitted.
inline constexpr int64_t kBeforeSolve = -1;

// SolverFaultHook is called by RunPreparedJob inside the same try block as
// the solver, so whatever it throws is handled exactly like an exception
// thrown by core. It must be thread-safe (jobs run concurrently).
using SolverFaultHook = void (*)(const PreparedJob& job, int64_t level);

// SetSolverFaultHookForTesting installs `hook` for every later job (nullptr
// removes it) and returns the previous hook.
SolverFaultHook SetSolverFaultHookForTesting(SolverFaultHook hook);

}  // namespace internal
}  // namespace pocketing::server

#endif  // POCKETING_SERVER_INTERNAL_FAULT_INJECTION_H_
