// Cooperative cancellation of an op's work. The evaluator makes its cancel
// flag current on the thread that runs an op; a long core (a map bake, say)
// takes a CancelCheck before its parallel loops and calls it in their bodies,
// which throws once the flag is set: the loop stops, and the exception
// unwinds the op, so no code goes on with half-made data.
#pragma once

#include <atomic>
#include <stdexcept>

namespace kiln {

// What a CancelCheck throws; the evaluator treats it as the cancellation it is,
// not as the op failing.
class OpCancelled : public std::runtime_error {
 public:
  OpCancelled() : std::runtime_error("cancelled") {}
};

// Makes `flag` (may be null: none) this thread's current cancel flag until
// destroyed, when the previous one comes back.
class ScopedCancelFlag {
 public:
  explicit ScopedCancelFlag(const std::atomic<bool>* flag);
  ~ScopedCancelFlag();
  ScopedCancelFlag(const ScopedCancelFlag&) = delete;
  ScopedCancelFlag& operator=(const ScopedCancelFlag&) = delete;

 private:
  const std::atomic<bool>* previous_;
};

// The cancel flag current on the constructing thread, for the parallel work
// that thread starts (TBB workers have none of their own). Cheap to copy and
// call; without a current flag it never throws.
class CancelCheck {
 public:
  CancelCheck();
  // Throws OpCancelled once the flag reads true.
  void operator()() const {
    if (flag_ && flag_->load(std::memory_order_relaxed)) throw OpCancelled();
  }

 private:
  const std::atomic<bool>* flag_;
};

}  // namespace kiln
