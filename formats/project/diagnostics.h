// Errors and warnings about project files, printed the way compilers print
// them (FILE:LINE:COL: error: ...) so that editors and CI link them to lines.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "formats/project/json_source.h"

namespace kiln {

enum class Severity { Error, Warning };

struct Diagnostic {
  Severity severity = Severity::Error;
  std::string file;
  SourcePos pos;
  std::string pointer;  // JSON pointer of the offending value ("" = the file)
  std::string op_id;    // empty when not about one op
  std::string message;  // what was expected and what was found
  std::string hint;     // "did you mean 'x'?" or empty

  // "FILE:LINE:COL: error: op 'id': /ops/1/params/x: MESSAGE; did you mean 'y'?"
  std::string format() const;
};

class Diagnostics {
 public:
  void add(Diagnostic d) { list_.push_back(std::move(d)); }

  // Reports about the value at `pointer` of `doc` (position looked up there).
  void error(const JsonDocument& doc, const std::string& pointer, std::string op_id,
             std::string message, std::string hint = {});
  void warning(const JsonDocument& doc, const std::string& pointer, std::string op_id,
               std::string message, std::string hint = {});
  // Reports about a member's key rather than its value (unknown keys).
  void key_error(const JsonDocument& doc, const std::string& pointer, std::string op_id,
                 std::string message, std::string hint = {});

  // Reports about a file as a whole (cannot open it, say).
  void file_error(const std::string& file, std::string message);

  bool has_errors() const;
  size_t error_count() const;
  size_t warning_count() const;
  const std::vector<Diagnostic>& all() const { return list_; }

  // Orders by file, line, column, so one run prints in reading order.
  void sort();

 private:
  std::vector<Diagnostic> list_;
};

// The candidate closest to `word` by edit distance, if it is close enough to
// be a likely typo; empty otherwise.
std::string nearest_name(std::string_view word, const std::vector<std::string>& candidates);

// "did you mean 'x'?" for nearest_name, or empty.
std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates);

}  // namespace kiln
