#include "formats/io/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <stdexcept>
#include <string_view>

namespace kiln {

namespace {

std::string errno_text() {
  return std::strerror(errno);
}

}  // namespace

namespace {

// Writes `bytes` to a new temporary beside `path` and returns its name; on
// failure throws, leaving no temporary behind.
std::filesystem::path write_temporary(const std::filesystem::path& path,
                                      std::span<const uint8_t> bytes) {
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
  return tmp;
}

void rename_into_place(const std::filesystem::path& tmp, const std::filesystem::path& path) {
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    std::string why = errno_text();
    ::unlink(tmp.c_str());
    throw std::runtime_error(path.string() + ": cannot replace file: " + why);
  }
}

bool holds_bytes(const std::filesystem::path& path, std::span<const uint8_t> bytes) {
  std::error_code ec;
  const uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec || size != bytes.size()) return false;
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
  return same;
}

}  // namespace

void write_file_atomic(const std::filesystem::path& path, std::span<const uint8_t> bytes) {
  rename_into_place(write_temporary(path, bytes), path);
}

bool write_file_if_changed(const std::filesystem::path& path, std::span<const uint8_t> bytes) {
  if (holds_bytes(path, bytes)) return false;
  write_file_atomic(path, bytes);
  return true;
}

StagedFiles::~StagedFiles() {
  discard();
}

bool StagedFiles::stage_if_changed(const std::filesystem::path& path,
                                   std::span<const uint8_t> bytes) {
  if (holds_bytes(path, bytes)) return false;
  staged_.push_back({write_temporary(path, bytes), path});
  return true;
}

void StagedFiles::commit() {
  std::vector<Staged> staged = std::move(staged_);
  staged_.clear();
  for (size_t i = 0; i < staged.size(); ++i) {
    try {
      rename_into_place(staged[i].temporary, staged[i].path);
    } catch (...) {
      staged_.assign(staged.begin() + ptrdiff_t(i) + 1, staged.end());
      discard();
      throw;
    }
  }
}

void StagedFiles::discard() {
  for (const Staged& s : staged_) ::unlink(s.temporary.c_str());
  staged_.clear();
}

std::string temporary_target(const std::string& name) {
  auto digits = [](std::string_view t) {
    return !t.empty() &&
           std::all_of(t.begin(), t.end(), [](char c) { return c >= '0' && c <= '9'; });
  };
  // <target>.tmp.<pid>.<n>, with a target of at least one character.
  const std::string_view n(name);
  const size_t last_dot = n.rfind('.');
  if (last_dot == std::string_view::npos || last_dot < 6) return {};
  const size_t pid_dot = n.rfind('.', last_dot - 1);
  if (pid_dot == std::string_view::npos || pid_dot < 5) return {};
  if (!digits(n.substr(last_dot + 1)) || !digits(n.substr(pid_dot + 1, last_dot - pid_dot - 1)) ||
      n.substr(pid_dot - 4, 4) != ".tmp")
    return {};
  return name.substr(0, pid_dot - 4);
}

size_t remove_stale_temporaries(const std::vector<std::filesystem::path>& paths,
                                std::chrono::seconds age) {
  namespace fs = std::filesystem;
  std::map<fs::path, std::set<std::string>> names_by_dir;
  for (const fs::path& p : paths) names_by_dir[p.parent_path()].insert(p.filename().string());
  const auto stale_before = fs::file_time_type::clock::now() - age;
  size_t removed = 0;
  for (const auto& [dir, names] : names_by_dir) {
    std::error_code ec;
    fs::directory_iterator it(dir.empty() ? fs::path(".") : dir, ec), end;
    for (; !ec && it != end; it.increment(ec)) {
      const std::string target = temporary_target(it->path().filename().string());
      if (target.empty() || !names.count(target)) continue;
      std::error_code time_ec;
      const auto mtime = fs::last_write_time(it->path(), time_ec);
      if (!time_ec && mtime < stale_before && fs::remove(it->path(), time_ec)) ++removed;
    }
  }
  return removed;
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
