#include "formats/io/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace kiln {

namespace {

std::string errno_text() {
  return std::strerror(errno);
}

}  // namespace

void write_file_atomic(const std::filesystem::path& path, std::span<const uint8_t> bytes) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (path.has_parent_path()) {
    fs::create_directories(path.parent_path(), ec);
    if (ec) throw std::runtime_error(path.string() + ": cannot create directory: " + ec.message());
  }
  // Unique per process and call, so parallel writers never share a temp file.
  static std::atomic<uint64_t> counter{0};
  fs::path tmp = path;
  tmp += ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
  int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(path.string() + ": cannot write: " + errno_text());
  size_t done = 0;
  while (done < bytes.size()) {
    ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      std::string why = errno_text();
      ::close(fd);
      ::unlink(tmp.c_str());
      throw std::runtime_error(path.string() + ": write failed: " + why);
    }
    done += size_t(n);
  }
  if (::close(fd) != 0) {
    std::string why = errno_text();
    ::unlink(tmp.c_str());
    throw std::runtime_error(path.string() + ": write failed: " + why);
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    std::string why = errno_text();
    ::unlink(tmp.c_str());
    throw std::runtime_error(path.string() + ": cannot replace file: " + why);
  }
}

bool write_file_if_changed(const std::filesystem::path& path, std::span<const uint8_t> bytes) {
  std::error_code ec;
  const uintmax_t size = std::filesystem::file_size(path, ec);
  if (!ec && size == bytes.size()) {
    // Compared in blocks, so a large output costs no second copy in memory.
    std::ifstream in(path, std::ios::binary);
    std::vector<char> block(size_t(1) << 20);
    size_t at = 0;
    bool same = bool(in);
    while (same && at < bytes.size()) {
      const size_t n = std::min(block.size(), bytes.size() - at);
      same = bool(in.read(block.data(), std::streamsize(n))) &&
             std::memcmp(block.data(), bytes.data() + at, n) == 0;
      at += n;
    }
    if (same) return false;
  }
  write_file_atomic(path, bytes);
  return true;
}

void write_file_atomic(const std::filesystem::path& path, const std::string& text) {
  write_file_atomic(
      path, std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(text.data()), text.size()));
}

std::vector<uint8_t> read_file_bytes(const std::filesystem::path& path, uint64_t max_bytes) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path.string() + ": cannot open file");
  in.seekg(0, std::ios::end);
  std::streamoff size = in.tellg();
  if (size < 0) throw std::runtime_error(path.string() + ": cannot read file");
  if (uint64_t(size) > max_bytes)
    throw std::runtime_error(path.string() + ": file is " + std::to_string(size) +
                             " bytes, more than the limit of " + std::to_string(max_bytes));
  in.seekg(0, std::ios::beg);
  std::vector<uint8_t> bytes(static_cast<size_t>(size));
  if (size > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), size))
    throw std::runtime_error(path.string() + ": cannot read file");
  return bytes;
}

}  // namespace kiln
