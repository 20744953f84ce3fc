// Running code on an exact number of threads, for tests that compare results
// across thread counts.
#pragma once

#include <cstddef>
#include <utility>

#include <tbb/global_control.h>
#include <tbb/task_arena.h>

namespace kiln::test {

// How many threads the "many" side of a thread-count comparison uses: more
// than a small CI machine has cores, so the work is split differently from
// one thread's even there (the default pool of a one- or two-core machine
// would compare one or two threads with one).
inline constexpr int kManyThreads = 4;

// Runs `f` on exactly `threads` threads, past the machine's core count if
// need be, and returns its result.
template <class F>
auto on_threads(int threads, F&& f) {
  tbb::global_control allow(tbb::global_control::max_allowed_parallelism, size_t(threads));
  tbb::task_arena arena(threads);
  return arena.execute(std::forward<F>(f));
}

}  // namespace kiln::test
