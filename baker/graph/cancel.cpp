#include "baker/graph/cancel.h"

namespace kiln {

namespace {

thread_local const std::atomic<bool>* t_current = nullptr;

}  // namespace

ScopedCancelFlag::ScopedCancelFlag(const std::atomic<bool>* flag) : previous_(t_current) {
  t_current = flag;
}

ScopedCancelFlag::~ScopedCancelFlag() {
  t_current = previous_;
}

CancelCheck::CancelCheck() : flag_(t_current) {}

}  // namespace kiln
