#include "baker/cli/progress.h"

#include <fmt/format.h>

namespace kiln {

void ProgressPrinter::on_event(const BakeProgress& p) {
  done_ = p.done;
  total_ = p.total;
  if (verbosity_ == Verbosity::Verbose && p.finished) {
    clear();
    fmt::print(stderr, "  [{}/{}] {} ({}) {:.1f} ms\n", p.done, p.total, p.op_id, p.op_name, p.ms);
  }
  if (!terminal_ || verbosity_ == Verbosity::Quiet) return;
  auto now = std::chrono::steady_clock::now();
  // Redrawing more often than 20 times a second only costs time.
  if (line_shown_ && now - last_draw_ < std::chrono::milliseconds(50) && p.done != p.total) return;
  last_draw_ = now;
  double secs = std::chrono::duration<double>(now - start_).count();
  std::string line = fmt::format("[{}/{}] {} {} {:.1f}s", done_, total_, p.op_id, p.op_name, secs);
  if (line.size() > 78) line.resize(78);
  fmt::print(stderr, "\r\x1b[2K{}", line);
  std::fflush(stderr);
  line_shown_ = true;
}

void ProgressPrinter::clear() {
  if (!line_shown_) return;
  fmt::print(stderr, "\r\x1b[2K");
  std::fflush(stderr);
  line_shown_ = false;
}

}  // namespace kiln
