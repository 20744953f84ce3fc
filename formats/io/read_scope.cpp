#include "formats/io/read_scope.h"

#include <algorithm>
#include <cctype>
#include <system_error>

namespace kiln {
namespace fs = std::filesystem;
namespace {

// Absolute, with links of the existing part followed and `.`/`..` removed.
// weakly_canonical only fails on I/O errors such as a permission problem.
fs::path real_path(const fs::path& p) {
  std::error_code ec;
  fs::path abs = fs::absolute(p, ec);
  if (ec) throw PathError("cannot be resolved: " + ec.message());
  fs::path real = fs::weakly_canonical(abs, ec);
  if (ec) throw PathError("cannot be resolved: " + ec.message());
  return real;
}

bool is_within(const fs::path& path, const fs::path& folder) {
  if (folder.empty()) return false;
  auto f = folder.begin(), p = path.begin();
  for (; f != folder.end(); ++f, ++p) {
    // A trailing separator shows up as one empty last element.
    if (f->empty() && std::next(f) == folder.end()) return true;
    if (p == path.end() || *p != *f) return false;
  }
  return true;
}

}  // namespace

bool has_uri_scheme(std::string_view r) {
  // RFC 3986: ALPHA *( ALPHA / DIGIT / "+" / "-" / "." ) ":"
  if (r.empty() || !std::isalpha(static_cast<unsigned char>(r[0]))) return false;
  for (size_t i = 1; i < r.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(r[i]);
    if (c == ':') return true;
    if (!std::isalnum(c) && c != '+' && c != '-' && c != '.') return false;
  }
  return false;
}

ReadScope::ReadScope(const fs::path& root, const std::vector<fs::path>& allowed)
    : root_(real_path(root)) {
  for (const fs::path& a : allowed) allowed_.push_back(real_path(a));
}

bool ReadScope::admits(const fs::path& path) const {
  if (is_within(path, root_)) return true;
  return std::any_of(allowed_.begin(), allowed_.end(),
                     [&](const fs::path& a) { return is_within(path, a); });
}

fs::path ReadScope::resolve(const fs::path& base, std::string_view reference) const {
  if (reference.empty()) throw PathError("an empty path names no file");
  if (reference.find('\0') != std::string_view::npos)
    throw PathError("a path may not contain a NUL byte");
  if (has_uri_scheme(reference))
    throw PathError("URIs are not read, only paths relative to the file that names them");
  const fs::path written(reference);
  const bool absolute = written.is_absolute();
  const fs::path real = real_path(absolute ? written : base / written);
  const bool in_allowed = std::any_of(allowed_.begin(), allowed_.end(),
                                      [&](const fs::path& a) { return is_within(real, a); });
  if (in_allowed) return real;
  if (absolute)
    throw PathError(
        "absolute paths are not read unless --allow-path opens their folder; write the path "
        "relative to the file that names it");
  if (!is_within(real, root_)) {
    std::string why = "resolves to \"" + real.string() + "\", outside the project root \"" +
                      root_.string() + "\"";
    why += " (--root and --allow-path open more)";
    throw PathError(why);
  }
  return real;
}

}  // namespace kiln
