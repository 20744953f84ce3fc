#include "baker/bake/export_options.h"

#include <algorithm>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "packer/program_kinds.h"
#include "packer/surface_attributes.h"

namespace kiln {

namespace {

using nlohmann::json;

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

// Reads the values of one export's settings, reporting against its pointers.
class Reader {
 public:
  Reader(const ExportDecl& x, const JsonDocument& doc, Diagnostics& diags)
      : x_(x), doc_(doc), diags_(diags) {}

  void error(const std::string& ptr, const std::string& what) {
    diags_.error(doc_, x_.pointer + ptr, "", fmt::format("export '{}': {}", x_.name, what));
    ok_ = false;
  }

  // An object with only the given keys, or null.
  bool object(const json& v, const std::string& ptr, const std::vector<std::string>& keys) {
    if (v.is_null()) return false;
    if (!v.is_object()) {
      error(ptr, "expected an object");
      return false;
    }
    for (const auto& [k, _] : v.items())
      if (std::find(keys.begin(), keys.end(), k) == keys.end())
        error(ptr + "/" + k, fmt::format("unknown key '{}' (known: {})", k, join(keys)));
    return true;
  }

  // One of `names` -> values[i].
  template <class E>
  void choice(const json& parent, const std::string& key, const std::string& ptr,
              const std::vector<std::pair<std::string, E>>& options, E& out) {
    if (!parent.contains(key)) return;
    const json& v = parent[key];
    std::vector<std::string> names;
    for (const auto& [n, _] : options) names.push_back(n);
    if (v.is_string())
      for (const auto& [n, e] : options)
        if (v.get<std::string>() == n) {
          out = e;
          return;
        }
    error(ptr, fmt::format("expected one of {}", join(names)));
  }

  bool ok() const { return ok_; }

 private:
  const ExportDecl& x_;
  const JsonDocument& doc_;
  Diagnostics& diags_;
  bool ok_ = true;
};

// An explicit "attributes" list: known names, position first, none twice.
void read_attributes(Reader& r, const json& a, ProgramOptions& p) {
  if (!a.is_array()) {
    r.error("/vertex/attributes", "expected an array of attribute names");
    return;
  }
  std::vector<std::string> attrs;
  for (size_t i = 0; i < a.size(); ++i) {
    const std::string ptr = "/vertex/attributes/" + std::to_string(i);
    if (!a[i].is_string() || !find_surface_attribute(a[i].get<std::string>())) {
      r.error(ptr, "expected one of " + surface_attribute_names());
      continue;
    }
    const std::string name = a[i].get<std::string>();
    if (std::find(attrs.begin(), attrs.end(), name) != attrs.end())
      r.error(ptr, fmt::format("'{}' is listed twice", name));
    else
      attrs.push_back(name);
  }
  if (attrs.empty() || attrs.front() != surface_name(Surface::position))
    r.error("/vertex/attributes", "the first attribute must be \"position\"");
  else
    p.attributes = attrs;
}

}  // namespace

bool read_export_options(const ExportDecl& x, const JsonDocument& doc, Diagnostics& diags,
                         ExportOptions& out) {
  Reader r(x, doc, diags);
  ProgramOptions& p = out.program;
  p.program = x.program;
  const ProgramKind* kind = find_program_kind(p.program);
  const bool vertex_program = kind && kind->vertex_layout;
  const bool sprite_program = kind && kind->sprite_quads;
  if (!x.vertex.is_null() && !vertex_program)
    r.error("/vertex", fmt::format("\"vertex\" applies to the static and dynamic programs, not "
                                   "'{}' (its layout is fixed: docs/programs.md)",
                                   p.program));
  if (!x.sprites.is_null() && !sprite_program)
    r.error(
        "/sprites",
        fmt::format("\"sprites\" applies to the sprites and trees programs, not '{}'", p.program));

  // A dynamic mesh's positions are rewritten every frame and may leave the
  // box a unorm16 decode is fitted to, so they stay float32 unless asked.
  if (kind && kind->moving_positions) p.position = PositionStorage::float32;
  if (r.object(x.vertex, "/vertex",
               {"attributes", "precision", "position", "normal", "uv", "color"})) {
    const json& v = x.vertex;
    if (v.contains("attributes")) read_attributes(r, v["attributes"], p);
    bool float32 = false;
    r.choice<bool>(v, "precision", "/vertex/precision", {{"compact", false}, {"float32", true}},
                   float32);
    if (float32) use_float32_storage(p);
    r.choice<PositionStorage>(
        v, "position", "/vertex/position",
        {{"float32", PositionStorage::float32}, {"unorm16", PositionStorage::unorm16}}, p.position);
    r.choice<NormalStorage>(v, "normal", "/vertex/normal",
                            {{"float32", NormalStorage::float32},
                             {"oct16", NormalStorage::oct16},
                             {"snorm8", NormalStorage::snorm8}},
                            p.normal);
    r.choice<UvStorage>(v, "uv", "/vertex/uv",
                        {{"float32", UvStorage::float32}, {"float16", UvStorage::float16}}, p.uv);
    r.choice<ColorStorage>(v, "color", "/vertex/color",
                           {{"float32", ColorStorage::float32}, {"unorm8", ColorStorage::unorm8}},
                           p.color);
  }

  // Quantised vertices are what meshopt's codecs are made for; the other
  // programs store float32 and keep plain zstd.
  if (!vertex_program) out.compression = GeoCompression::zstd;
  if (!x.compression.is_null()) {
    const json wrapper{{"compression", x.compression}};
    r.choice<GeoCompression>(wrapper, "compression", "/compression",
                             {{"none", GeoCompression::none},
                              {"zstd", GeoCompression::zstd},
                              {"meshopt", GeoCompression::meshopt},
                              {"meshopt_zstd", GeoCompression::meshopt_zstd},
                              {"draco", GeoCompression::draco}},
                             out.compression);
  }

  if (r.object(x.sprites, "/sprites", {"source", "size"})) {
    r.choice<SpriteSource>(x.sprites, "source", "/sprites/source",
                           {{"vertices", SpriteSource::vertices}, {"faces", SpriteSource::faces}},
                           p.sprite_source);
    if (x.sprites.contains("size")) {
      const json& s = x.sprites["size"];
      if (!s.is_number() || !(s.get<double>() > 0.0) || s.get<double>() > 1e6)
        r.error("/sprites/size", "expected a number in (0, 1e6]");
      else
        p.sprite_size = s.get<float>();
    }
  }
  return r.ok();
}

}  // namespace kiln
