#include "baker/cli/inspect.h"

#include <cstring>
#include <iostream>

#include <fmt/format.h>

#include <meshoptimizer.h>

#include "formats/gltf/glb_summary.h"
#include "formats/io/atomic_file.h"
#include "formats/pack/pack_chunks.h"
#include "formats/pack/pack_reader.h"

namespace kiln {

using nlohmann::json;

namespace {

const char* kind_name(ChunkKind k) {
  switch (k) {
    case ChunkKind::Meta:
      return "meta";
    case ChunkKind::GeoBuffer:
      return "geobuffer";
    case ChunkKind::Texture:
      return "texture";
    case ChunkKind::QuadIndices:
      return "quads";
  }
  return "?";
}

const char* primitive_name(PrimitiveKind p) {
  switch (p) {
    case PrimitiveKind::Triangles:
      return "triangles";
    case PrimitiveKind::Lines:
      return "lines";
    case PrimitiveKind::Points:
      return "points";
  }
  return "?";
}

json layout_json(const std::vector<GeoAttributeDesc>& attributes) {
  json layout = json::array();
  for (const GeoAttributeDesc& a : attributes)
    layout.push_back({{"semantic", semantic_name(a.semantic)},
                      {"format", attribute_format_name(a.format)},
                      {"offset", a.offset}});
  return layout;
}

// Average cache miss ratio of a triangle list (transformed vertices per
// triangle with a 16-entry FIFO cache, meshoptimizer's measure): 0.5 is ideal
// for big grids, 3 is no reuse at all.
double acmr(const GeoBufferChunk& g) {
  std::vector<unsigned int> idx(g.index_count);
  for (uint32_t i = 0; i < g.index_count; ++i) {
    uint32_t v = 0;
    std::memcpy(&v, g.indices.data() + size_t(i) * g.index_size, g.index_size);
    idx[i] = v;
  }
  return meshopt_analyzeVertexCache(idx.data(), idx.size(), g.vertex_count, 16, 0, 0).acmr;
}

const char* pixel_format_name(PixelFormat f) {
  switch (f) {
    case PixelFormat::RGBA8_SRGB:
      return "rgba8_srgb";
    case PixelFormat::RGBA8_UNORM:
      return "rgba8_unorm";
    case PixelFormat::RGBA16_UNORM:
      return "rgba16_unorm";
    case PixelFormat::BC1_UNORM:
      return "bc1_unorm";
    case PixelFormat::BC1_SRGB:
      return "bc1_srgb";
    case PixelFormat::BC3_UNORM:
      return "bc3_unorm";
    case PixelFormat::BC3_SRGB:
      return "bc3_srgb";
    case PixelFormat::BC4_UNORM:
      return "bc4_unorm";
    case PixelFormat::BC5_UNORM:
      return "bc5_unorm";
  }
  return "?";
}

}  // namespace

json inspect_pack(const std::filesystem::path& path) {
  PackReader reader = PackReader::open(path);
  json chunks = json::array(), geobuffers = json::array(), textures = json::array();
  json meta, quads;
  for (size_t i = 0; i < reader.chunk_count(); ++i) {
    const ChunkInfo& c = reader.chunk(i);
    std::vector<uint8_t> bytes = reader.decode(i);  // verifies the checksum
    chunks.push_back({{"index", i},
                      {"name", c.name},
                      {"kind", kind_name(c.kind)},
                      {"codec", codec_name(c.codec)},
                      {"stored_bytes", c.stored_size},
                      {"decoded_bytes", c.decoded_size}});
    std::string where = fmt::format("chunk {} '{}': ", i, c.name);
    try {
      if (c.kind == ChunkKind::Meta) {
        meta = json::parse(bytes.begin(), bytes.end());
      } else if (c.kind == ChunkKind::GeoBuffer) {
        GeoBufferChunk g = parse_geobuffer_chunk(bytes);
        json streams = json::array();
        size_t data_bytes = g.vertices.size() + g.indices.size();
        for (const GeoStreamDesc& st : g.streams) {
          streams.push_back({{"name", st.name},
                             {"count", st.count},
                             {"stride", st.stride},
                             {"layout", layout_json(st.attributes)}});
          data_bytes += st.bytes.size();
        }
        const bool own = g.index_source == IndexSourceKind::Own;
        json gj{{"chunk", c.name},
                {"program", g.program},
                {"material", g.material},
                {"primitive", primitive_name(g.primitive)},
                {"dynamic", (g.flags & kGeoFlagDynamic) != 0},
                {"vertices", g.vertex_count},
                {"indices", g.index_count},
                {"index_source", own ? "own" : "shared_quads"},
                {"index_size", own ? g.index_size : 0},
                {"stride", g.stride},
                {"layout", layout_json(g.attributes)},
                {"streams", streams},
                {"bytes", data_bytes},
                {"acmr", nullptr}};
        if (own && g.primitive == PrimitiveKind::Triangles && g.index_count > 0)
          gj["acmr"] = acmr(g);
        for (const GeoAttributeDesc& a : g.attributes)
          if (a.semantic == AttributeSemantic::Position && a.format == AttributeFormat::Unorm16x4)
            gj["position_decode"] = {
                {"offset", {g.position_offset[0], g.position_offset[1], g.position_offset[2]}},
                {"scale", {g.position_scale[0], g.position_scale[1], g.position_scale[2]}}};
        geobuffers.push_back(gj);
      } else if (c.kind == ChunkKind::QuadIndices) {
        QuadIndexChunk q = parse_quad_index_chunk(bytes);
        quads = {{"chunk", c.name}, {"quads", q.quad_count}, {"index_size", q.index_size}};
      } else if (c.kind == ChunkKind::Texture) {
        TextureChunk t = parse_texture_chunk(bytes);
        textures.push_back({{"chunk", c.name},
                            {"width", t.width},
                            {"height", t.height},
                            {"format", pixel_format_name(t.format)},
                            {"levels", t.levels.size()}});
      }
    } catch (const json::exception& e) {
      throw PackError(where + "meta is not valid JSON: " + e.what());
    } catch (const PackError& e) {
      throw PackError(where + e.what());
    }
  }
  if (meta.is_null()) throw PackError("the pack has no meta chunk");
  return {{"kind", "kpack"},
          {"file", path.string()},
          {"bytes", reader.bytes().size()},
          {"name", meta.value("name", "")},
          {"chunks", chunks},
          {"geobuffers", geobuffers},
          {"shared_quads", quads},
          {"textures", textures},
          {"materials", meta.value("materials", json::array())},
          {"exports", meta.value("exports", json::array())}};
}

namespace {

void print_pack_text(const json& s) {
  fmt::print("{}: kiln pack '{}', {} bytes, {} chunks, all checksums ok\n",
             s["file"].get<std::string>(), s["name"].get<std::string>(), s["bytes"].get<uint64_t>(),
             s["chunks"].size());
  for (const json& c : s["chunks"])
    fmt::print("  chunk {:>3} {:<10} {:<12} {:>10} -> {:>10} bytes  {}\n", c["index"].get<int>(),
               c["kind"].get<std::string>(), c["codec"].get<std::string>(),
               c["stored_bytes"].get<uint64_t>(), c["decoded_bytes"].get<uint64_t>(),
               c["name"].get<std::string>());
  for (const json& g : s["geobuffers"]) {
    std::string layout;
    for (const json& a : g["layout"]) {
      if (!layout.empty()) layout += '+';
      layout += a["semantic"].get<std::string>() + ":" + a["format"].get<std::string>();
    }
    std::string index = g["index_source"] == "own"
                            ? fmt::format("{} indices ({}-byte)", g["indices"].get<uint64_t>(),
                                          g["index_size"].get<int>())
                            : fmt::format("{} shared quad indices", g["indices"].get<uint64_t>());
    std::string extra;
    if (!g["acmr"].is_null()) extra += fmt::format(", ACMR {:.3f}", g["acmr"].get<double>());
    if (g["dynamic"].get<bool>()) extra += ", dynamic";
    for (const json& st : g["streams"])
      extra += fmt::format(", stream {} ({} x {} bytes)", st["name"].get<std::string>(),
                           st["count"].get<uint64_t>(), st["stride"].get<int>());
    fmt::print(
        "  geobuffer {}: {} program, material slot {}, {}, {} vertices, {}, {} bytes, {}{}\n",
        g["chunk"].get<std::string>(), g["program"].get<std::string>(), g["material"].get<int>(),
        g["primitive"].get<std::string>(), g["vertices"].get<uint64_t>(), index,
        g["bytes"].get<uint64_t>(), layout, extra);
  }
  for (const json& t : s["textures"])
    fmt::print("  texture {}: {}x{} {}, {} level(s)\n", t["chunk"].get<std::string>(),
               t["width"].get<int>(), t["height"].get<int>(), t["format"].get<std::string>(),
               t["levels"].get<int>());
  for (const json& m : s["materials"]) fmt::print("  material {}\n", m.value("name", "?"));
  for (const json& e : s["exports"])
    fmt::print("  export {} ({})\n", e.value("name", "?"), e.value("kind", "?"));
}

void print_glb_text(const std::string& path, const json& s) {
  fmt::print(
      "{}: glTF binary, {} bytes, {} mesh(es), {} primitive(s), {} vertices, {} triangles, "
      "{} lines, {} material(s), {} image(s)\n",
      path, s.value("bytes", 0), s.value("meshes", 0), s.value("primitives", 0),
      s.value("vertices", 0), s.value("triangles", 0), s.value("lines", 0), s["materials"].size(),
      s.value("images", 0));
}

}  // namespace

int run_inspect(const std::string& path, bool as_json) {
  try {
    std::vector<uint8_t> head = read_file_bytes(path);
    if (head.size() >= 8 && std::memcmp(head.data(), kPackMagic, 8) == 0) {
      head.clear();
      json s = inspect_pack(path);
      if (as_json)
        std::cout << s.dump(2) << "\n";
      else
        print_pack_text(s);
      return 0;
    }
    if (head.size() >= 4 && std::memcmp(head.data(), "glTF", 4) == 0) {
      json s = summarize_glb(head);
      s["kind"] = "glb";
      s["file"] = path;
      if (as_json)
        std::cout << s.dump(2) << "\n";
      else
        print_glb_text(path, s);
      return 0;
    }
    fmt::print(stderr, "kiln: error: {}: neither a kiln pack nor a binary glTF file\n", path);
  } catch (const std::exception& e) {
    std::string msg = e.what();
    // PackReader messages from open() already start with the path.
    if (msg.rfind(path, 0) != 0) msg = path + ": " + msg;
    fmt::print(stderr, "kiln: error: {}\n", msg);
  }
  return 1;
}

}  // namespace kiln
