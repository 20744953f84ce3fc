// Progress output of `kiln bake`: a live line on a terminal, plain lines
// (or nothing) elsewhere, so CI logs stay readable.
#pragma once

#include <chrono>
#include <cstdio>
#include <string>

#include "baker/bake/bake.h"

namespace kiln {

enum class Verbosity { Quiet, Normal, Verbose };

class ProgressPrinter {
 public:
  ProgressPrinter(Verbosity v, bool terminal) : verbosity_(v), terminal_(terminal) {}
  // Receives the bake's progress events (already serialised by the bake).
  void on_event(const BakeProgress& p);
  // Erases the live line, if one is shown.
  void clear();

 private:
  Verbosity verbosity_;
  bool terminal_;
  bool line_shown_ = false;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_draw_{};
  size_t done_ = 0, total_ = 0;
};

}  // namespace kiln
