#include "baker/cli/inspect.h"

#include <cstring>
#include <iostream>

#include <fmt/format.h>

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
  }
  return "?";
}

const char* codec_name(Codec c) {
  return c == Codec::Zstd ? "zstd" : "none";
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
  json meta;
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
        json layout = json::array();
        for (const GeoAttributeDesc& a : g.attributes) layout.push_back(semantic_name(a.semantic));
        geobuffers.push_back({{"chunk", c.name},
                              {"program", g.program},
                              {"material", g.material},
                              {"vertices", g.vertex_count},
                              {"indices", g.index_count},
                              {"index_size", g.index_size},
                              {"stride", g.stride},
                              {"layout", layout},
                              {"bytes", g.vertices.size() + g.indices.size()}});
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
    fmt::print("  chunk {:>3} {:<10} {:<4} {:>10} -> {:>10} bytes  {}\n", c["index"].get<int>(),
               c["kind"].get<std::string>(), c["codec"].get<std::string>(),
               c["stored_bytes"].get<uint64_t>(), c["decoded_bytes"].get<uint64_t>(),
               c["name"].get<std::string>());
  for (const json& g : s["geobuffers"]) {
    std::string layout;
    for (const json& a : g["layout"]) {
      if (!layout.empty()) layout += '+';
      layout += a.get<std::string>();
    }
    fmt::print(
        "  geobuffer {}: {} program, material slot {}, {} vertices, {} indices ({}-byte), {}\n",
        g["chunk"].get<std::string>(), g["program"].get<std::string>(), g["material"].get<int>(),
        g["vertices"].get<uint64_t>(), g["indices"].get<uint64_t>(), g["index_size"].get<int>(),
        layout);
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
      "{} material(s), {} image(s)\n",
      path, s.value("bytes", 0), s.value("meshes", 0), s.value("primitives", 0),
      s.value("vertices", 0), s.value("triangles", 0), s["materials"].size(), s.value("images", 0));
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
