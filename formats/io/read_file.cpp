#include "formats/io/read_file.h"

#include <fstream>
#include <stdexcept>
#include <system_error>

namespace kiln {

std::string in_quotes(std::string_view s) {
  // Built with += to keep GCC 12's -Wrestrict false positive on
  // literal + string away.
  std::string q = "\"";
  q += s;
  q += '"';
  return q;
}

void require_regular_file(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw std::runtime_error(in_quotes(path.string()) +
                             ": file does not exist or is not a regular file");
}

std::string read_file_text(const std::filesystem::path& path, uint64_t max_bytes) {
  require_regular_file(path);
  const std::string prefix = in_quotes(path.string()) + ": ";
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(prefix + "cannot read the file");
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) throw std::runtime_error(prefix + "cannot read the file");
  if (uint64_t(size) > max_bytes)
    throw std::runtime_error(prefix + "the file is " + std::to_string(size) +
                             " bytes, more than the limit of " + std::to_string(max_bytes));
  in.seekg(0, std::ios::beg);
  std::string text(static_cast<size_t>(size), '\0');
  if (size > 0 && !in.read(text.data(), size))
    throw std::runtime_error(prefix + "cannot read the file");
  return text;
}

}  // namespace kiln
