#include "formats/project/diagnostics.h"

#include <algorithm>
#include <tuple>

#include <fmt/format.h>

namespace kiln {

std::string Diagnostic::format() const {
  std::string out = fmt::format("{}:{}:{}: {}: ", file, pos.line, pos.col,
                                severity == Severity::Error ? "error" : "warning");
  if (!op_id.empty()) out += fmt::format("op '{}': ", op_id);
  if (!pointer.empty()) out += pointer + ": ";
  out += message;
  if (!hint.empty()) out += "; " + hint;
  return out;
}

void Diagnostics::error(const JsonDocument& doc, const std::string& pointer, std::string op_id,
                        std::string message, std::string hint) {
  list_.push_back({Severity::Error, doc.file, doc.at(pointer), pointer, std::move(op_id),
                   std::move(message), std::move(hint)});
}

void Diagnostics::warning(const JsonDocument& doc, const std::string& pointer, std::string op_id,
                          std::string message, std::string hint) {
  list_.push_back({Severity::Warning, doc.file, doc.at(pointer), pointer, std::move(op_id),
                   std::move(message), std::move(hint)});
}

void Diagnostics::key_error(const JsonDocument& doc, const std::string& pointer, std::string op_id,
                            std::string message, std::string hint) {
  list_.push_back({Severity::Error, doc.file, doc.key_at(pointer), pointer, std::move(op_id),
                   std::move(message), std::move(hint)});
}

void Diagnostics::file_error(const std::string& file, std::string message) {
  list_.push_back({Severity::Error, file, {1, 1}, "", "", std::move(message), ""});
}

bool Diagnostics::has_errors() const {
  return error_count() > 0;
}

size_t Diagnostics::error_count() const {
  return size_t(std::count_if(list_.begin(), list_.end(),
                              [](const Diagnostic& d) { return d.severity == Severity::Error; }));
}

size_t Diagnostics::warning_count() const {
  return list_.size() - error_count();
}

void Diagnostics::sort() {
  std::stable_sort(list_.begin(), list_.end(), [](const Diagnostic& a, const Diagnostic& b) {
    return std::tie(a.file, a.pos.line, a.pos.col) < std::tie(b.file, b.pos.line, b.pos.col);
  });
}

namespace {

size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      size_t up = row[j];
      size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + cost});
      diag = up;
    }
  }
  return row[b.size()];
}

}  // namespace

std::string nearest_name(std::string_view word, const std::vector<std::string>& candidates) {
  // Long inputs would make the quadratic distance costly for nothing: no
  // name in a project is that long.
  if (word.size() > 256) return {};
  std::string best;
  size_t best_d = SIZE_MAX;
  for (const std::string& c : candidates) {
    size_t d = edit_distance(word, c);
    if (d < best_d) {
      best_d = d;
      best = c;
    }
  }
  // A third of the length (at least 2 edits) is a typo; more is a different name.
  size_t allowed = std::max<size_t>(2, word.size() / 3);
  return best_d <= allowed && best_d > 0 ? best : std::string();
}

std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates) {
  std::string n = nearest_name(word, candidates);
  return n.empty() ? std::string() : "did you mean '" + n + "'?";
}

}  // namespace kiln
