#include "formats/obj/obj_reader.h"

#include <charconv>
#include <cmath>
#include <iterator>
#include <stdexcept>
#include <unordered_map>

#include "formats/io/read_file.h"
#include "formats/io/read_scope.h"

namespace kiln {
namespace {

// Past this an index no longer fits the 32-bit corner arrays (kObjNone is
// reserved).
constexpr size_t kMaxElements = UINT32_MAX - 1;

class LineParser {
 public:
  LineParser(std::string_view line, size_t number) : rest_(line), number_(number) {}

  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error("line " + std::to_string(number_) + ": " + what);
  }

  // The next whitespace-separated token, empty at the end of the line.
  std::string_view token() {
    size_t b = 0;
    while (b < rest_.size() && (rest_[b] == ' ' || rest_[b] == '\t')) ++b;
    size_t e = b;
    while (e < rest_.size() && rest_[e] != ' ' && rest_[e] != '\t') ++e;
    std::string_view t = rest_.substr(b, e - b);
    rest_ = rest_.substr(e);
    return t;
  }

  // The rest of the line without surrounding whitespace (names may hold spaces).
  std::string_view remainder() {
    size_t b = 0, e = rest_.size();
    while (b < e && (rest_[b] == ' ' || rest_[b] == '\t')) ++b;
    while (e > b && (rest_[e - 1] == ' ' || rest_[e - 1] == '\t')) --e;
    std::string_view t = rest_.substr(b, e - b);
    rest_ = {};
    return t;
  }

  // Between `min` and `max` finite numbers, then the end of the line.
  size_t numbers(float* out, size_t min, size_t max, const char* what) {
    size_t n = 0;
    for (std::string_view t = token(); !t.empty(); t = token()) {
      if (n == max) fail(std::string("too many numbers for ") + what);
      double d = 0.0;
      auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), d);
      if (ec != std::errc() || end != t.data() + t.size()) fail(in_quotes(t) + " is not a number");
      if (!std::isfinite(float(d))) fail(in_quotes(t) + " is not a finite number");
      out[n++] = float(d);
    }
    if (n < min)
      fail(std::string(what) + " needs at least " + std::to_string(min) + " numbers, found " +
           std::to_string(n));
    return n;
  }

  // A 1-based or negative (relative) OBJ index into `count` elements, 0-based.
  uint32_t index(std::string_view t, size_t count, const char* what) const {
    if (t.empty()) fail(std::string("missing ") + what + " index");
    long long i = 0;
    auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), i);
    if (ec != std::errc() || end != t.data() + t.size())
      fail(in_quotes(t) + " is not a " + what + " index");
    const long long n = (long long)count;
    if (i == 0) fail(std::string(what) + " index 0 (OBJ indices start at 1)");
    const long long resolved = i > 0 ? i - 1 : n + i;
    if (resolved < 0 || resolved >= n)
      fail(std::string(what) + " index " + std::string(t) + " is out of range (" +
           std::to_string(count) + " defined so far)");
    return uint32_t(resolved);
  }

 private:
  std::string_view rest_;
  size_t number_;
};

}  // namespace

ObjMesh parse_obj(std::string_view text, const ReadScope* scope,
                  const std::filesystem::path& folder) {
  ObjMesh m;
  std::string current;  // the latest o, g or usemtl name
  std::unordered_map<std::string, uint32_t> slots;
  size_t line_number = 0;
  while (!text.empty()) {
    ++line_number;
    const size_t eol = text.find('\n');
    std::string_view line = text.substr(0, eol);
    text = eol == std::string_view::npos ? std::string_view() : text.substr(eol + 1);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (const size_t hash = line.find('#'); hash != std::string_view::npos)
      line = line.substr(0, hash);
    LineParser p(line, line_number);
    const std::string_view kw = p.token();
    if (kw.empty()) continue;
    if (kw == "v") {
      float x[6];
      const size_t n = p.numbers(x, 3, 6, "v");
      if (n == 5) p.fail("v takes x y z [w] or x y z r g b, found 5 numbers");
      if (m.positions.size() >= kMaxElements) p.fail("too many vertices");
      // With colours on some vertices only, the others are white.
      if (n == 6 && m.colors.size() < m.positions.size())
        m.colors.resize(m.positions.size(), glm::vec3(1.0f));
      m.positions.push_back({x[0], x[1], x[2]});
      if (n == 6)
        m.colors.push_back({x[3], x[4], x[5]});
      else if (!m.colors.empty())
        m.colors.push_back(glm::vec3(1.0f));
    } else if (kw == "vt") {
      float x[3] = {0, 0, 0};
      p.numbers(x, 1, 3, "vt");
      if (m.uvs.size() >= kMaxElements) p.fail("too many texture coordinates");
      m.uvs.push_back({x[0], x[1]});
    } else if (kw == "vn") {
      float x[3];
      p.numbers(x, 3, 3, "vn");
      if (m.normals.size() >= kMaxElements) p.fail("too many normals");
      m.normals.push_back({x[0], x[1], x[2]});
    } else if (kw == "f") {
      int form = -1;  // bit 0: has vt, bit 1: has vn
      size_t corners = 0;
      for (std::string_view t = p.token(); !t.empty(); t = p.token()) {
        const size_t s1 = t.find('/');
        const size_t s2 = s1 == std::string_view::npos ? s1 : t.find('/', s1 + 1);
        if (s2 != std::string_view::npos && t.find('/', s2 + 1) != std::string_view::npos)
          p.fail("corner " + in_quotes(t) + " has more than three parts");
        const std::string_view vs = t.substr(0, s1);
        const std::string_view ts =
            s1 == std::string_view::npos
                ? std::string_view()
                : t.substr(s1 + 1,
                           s2 == std::string_view::npos ? std::string_view::npos : s2 - s1 - 1);
        const std::string_view ns =
            s2 == std::string_view::npos ? std::string_view() : t.substr(s2 + 1);
        if (s2 != std::string_view::npos && ns.empty())
          p.fail("corner " + in_quotes(t) + " has an empty normal index");
        if (s1 != std::string_view::npos && s2 == std::string_view::npos && ts.empty())
          p.fail("corner " + in_quotes(t) + " has an empty texture coordinate index");
        const int this_form = (ts.empty() ? 0 : 1) | (ns.empty() ? 0 : 2);
        if (form >= 0 && form != this_form)
          p.fail("face mixes corner forms (" + in_quotes(t) + ")");
        form = this_form;
        if (m.corner_position.size() >= kMaxElements) p.fail("too many face corners");
        m.corner_position.push_back(p.index(vs, m.positions.size(), "vertex"));
        m.corner_uv.push_back(ts.empty() ? kObjNone
                                         : p.index(ts, m.uvs.size(), "texture coordinate"));
        m.corner_normal.push_back(ns.empty() ? kObjNone : p.index(ns, m.normals.size(), "normal"));
        ++corners;
      }
      if (corners < 3) p.fail("a face needs at least 3 corners, found " + std::to_string(corners));
      m.face_begin.push_back(uint32_t(m.corner_position.size()));
      auto [it, inserted] = slots.try_emplace(current, uint32_t(m.materials.size()));
      if (inserted) m.materials.push_back(current);
      m.face_material.push_back(it->second);
    } else if (kw == "o" || kw == "g" || kw == "usemtl") {
      current = std::string(p.remainder());
    } else if (kw == "mtllib") {
      // Material libraries are not read (slots are named, materials are made
      // in the graph), but every path a project names must stay inside it,
      // read or not: a file naming /etc/passwd is refused, not half-trusted.
      for (std::string_view t = p.token(); !t.empty(); t = p.token()) {
        if (!scope) continue;
        try {
          scope->resolve(folder, t);
        } catch (const PathError& e) {
          p.fail("mtllib " + in_quotes(t) + ": " + e.what());
        }
      }
    } else if (kw == "s") {
      // Smoothing groups: the file's normals already say how it is shaded.
      p.remainder();
    } else {
      p.fail("unsupported statement " + in_quotes(kw) +
             " (only v, vt, vn, f, o, g, usemtl, s, mtllib)");
    }
  }
  return m;
}

ObjMesh read_obj_text(std::string_view text, const std::string& name, const ReadScope* scope,
                      const std::filesystem::path& folder) {
  try {
    return parse_obj(text, scope, folder);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(in_quotes(name) + ": " + e.what());
  }
}

ObjMesh read_obj(const std::filesystem::path& path, const ReadScope& scope,
                 uint64_t max_file_bytes) {
  const std::string text = read_file_text(path, max_file_bytes);
  return read_obj_text(text, path.string(), &scope, path.parent_path());
}

}  // namespace kiln
