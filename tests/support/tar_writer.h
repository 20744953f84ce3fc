// Tar archives built in tests, entry by entry, including the kinds a server
// must refuse (links, paths with '..'), which tar(1) will not write.
#pragma once

#include <cstdio>
#include <cstring>
#include <string>

namespace kiln::test {

// A POSIX ustar archive in memory.
class TarWriter {
 public:
  // A regular file.
  TarWriter& file(const std::string& name, const std::string& bytes) {
    header(name, '0', bytes.size(), "");
    out_ += bytes;
    out_.append((512 - bytes.size() % 512) % 512, '\0');
    return *this;
  }
  TarWriter& folder(const std::string& name) { return header(name, '5', 0, ""); }
  TarWriter& symlink(const std::string& name, const std::string& target) {
    return header(name, '2', 0, target);
  }
  TarWriter& hardlink(const std::string& name, const std::string& target) {
    return header(name, '1', 0, target);
  }

  // The archive, closed by its two zero blocks.
  std::string bytes() const { return out_ + std::string(1024, '\0'); }

 private:
  TarWriter& header(const std::string& name, char type, size_t size, const std::string& link) {
    char h[512] = {};
    std::snprintf(h, 100, "%s", name.c_str());
    std::snprintf(h + 100, 8, "%07o", 0644);
    std::snprintf(h + 108, 8, "%07o", 0);
    std::snprintf(h + 116, 8, "%07o", 0);
    std::snprintf(h + 124, 12, "%011zo", size);
    std::snprintf(h + 136, 12, "%011o", 0);
    std::memset(h + 148, ' ', 8);
    h[156] = type;
    std::snprintf(h + 157, 100, "%s", link.c_str());
    std::memcpy(h + 257, "ustar", 6);
    std::memcpy(h + 263, "00", 2);
    unsigned sum = 0;
    for (unsigned char c : h) sum += c;
    std::snprintf(h + 148, 8, "%06o", sum);
    out_.append(h, sizeof h);
    return *this;
  }

  std::string out_;
};

}  // namespace kiln::test
