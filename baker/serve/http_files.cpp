#include "baker/serve/http_files.h"

#include <algorithm>
#include <fstream>
#include <iterator>
#include <memory>
#include <utility>

namespace kiln {

namespace fs = std::filesystem;

const char* content_type(const fs::path& p) {
  static const std::pair<const char*, const char*> kTypes[] = {
      {".glb", "model/gltf-binary"},
      {".gltf", "model/gltf+json"},
      {".bin", "application/octet-stream"},
      {".png", "image/png"},
      {".jpg", "image/jpeg"},
      {".jpeg", "image/jpeg"},
      {".webp", "image/webp"},
      {".ktx2", "image/ktx2"},
      {".js", "text/javascript"},
      {".mjs", "text/javascript"},
      {".wasm", "application/wasm"},
      {".html", "text/html; charset=utf-8"},
      {".css", "text/css"},
      {".json", "application/json"},
  };
  std::string e = p.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return std::tolower(c); });
  for (const auto& [ext, type] : kTypes)
    if (e == ext) return type;
  return "application/octet-stream";
}

bool plain_name(const std::string& n) {
  return !n.empty() && n[0] != '.' &&
         n.find_first_of(std::string("/\\\0", 3)) == std::string::npos &&
         n.find("..") == std::string::npos;
}

std::optional<fs::path> file_in(const fs::path& dir, const std::string& name) {
  if (!plain_name(name)) return std::nullopt;
  fs::path p = dir / name;
  std::error_code ec;
  if (fs::symlink_status(p, ec).type() != fs::file_type::regular) return std::nullopt;
  return p;
}

bool send_file(const fs::path& p, httplib::Response& res) {
  std::ifstream f(p, std::ios::binary);
  if (!f) return false;
  auto body = std::make_shared<std::string>(std::istreambuf_iterator<char>(f),
                                            std::istreambuf_iterator<char>());
  if (f.bad()) return false;
  res.set_content_provider(body->size(), content_type(p),
                           [body](size_t offset, size_t length, httplib::DataSink& sink) {
                             return sink.write(body->data() + offset, length);
                           });
  return true;
}

}  // namespace kiln
