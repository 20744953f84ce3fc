// Pack benchmarks on the static GeoBuffer of a bumpy grid: 316 x 316 quads
// (199,712 triangles, 100,489 vertices) in the XZ plane over [-0.5, 0.5],
// heights y = 0.04 sin(6 pi u) cos(4 pi v) + 0.02 sin(14 pi (u + v)), smooth
// normals (smooth_corner_normals, 180 degrees), UVs over [0, 1]. Stored as the
// static program with unorm16 positions, oct16 normals and float16 UVs (a
// 16-byte vertex) and 32-bit indices. Figures are ratios against a baseline
// measured in the same run (docs/pack-performance.md):
//
//   build/tests/kiln_bench --benchmark_filter=Pack
//
// BM_PackSize/<codec>: stored bytes of the GeoBuffer chunk in a pack
// (PackReader chunk(i).stored_size, the chunk's header and layout included)
// against gltfpack -cc on the same mesh. The gltfpack side: the float32 mesh
// in grid order (one glTF primitive, each vertex once, rows of quads) written
// as a GLB by kiln's own writer (build_glb), run once per process through node:
//   gltfpack -i in.glb -o out.glb -cc -kv -vp 16 -vn 16 -vt 16
// -kv keeps the UVs (the GLB has no material, so gltfpack would drop them as
// unused); then 16-bit positions (integers with one uniform scale for all
// axes, as gltfpack always quantises), 16-bit normals (its octahedral filter,
// four 16-bit components) and 16-bit normalised UVs. No -noq: that stores
// float32, not the same bits. gltfpack's size is the sum of the compressed
// byteLength (EXT_meshopt_compression) of the bufferViews the mesh's
// accessors use: geometry only, no JSON or GLB framing.
// Counters: `kiln_bytes`, `gltfpack_bytes`, `x_gltfpack` = kiln / gltfpack
// (lower is better; target <= 0.9 for meshopt_zstd), `gltfpack_bin` the whole
// BIN chunk, `gltfpack_bin_zstd` that BIN chunk as one zstd frame at the
// pack's level 19 (as if the GLB were served zstd-compressed),
// `gltfpack_static_order` gltfpack's geometry bytes when given the float32
// static GeoBuffer in kiln's vertex order (its preview_scene) instead,
// `raw_bytes` kiln's vertex + index bytes. Skips (SkipWithError) when node or
// gltfpack (npm ci --prefix tests/tools) is missing.
//
// BM_PackSizeDefaults: the same for the pack of an export that sets nothing
// (every attribute the grid has, compact, meshopt_zstd), read as a bake reads
// it; `x_explicit` compares it with the explicit meshopt_zstd pack above and
// `x_float32_zstd` gives how much bigger the float32 + zstd opt-out is.
//
// BM_PackDecode/<codec>: PackReader::decode of that chunk (checksum, codec,
// size checks, a fresh vector), after one untimed call. Counters: `GB/s` of
// decoded vertex + index bytes (the GeoBuffer's vertices and indices, 4.0 MB;
// the chunk's few hundred header bytes and padding are left out) and
// `x_memcpy` = the time memcpy (best of 20 in this run, into a kept buffer)
// takes to copy those bytes / decode time, as texture_bench reports it: the
// fraction of memcpy speed decoding reaches. Target for meshopt_zstd: >= 1 GB/s.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numbers>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include <unistd.h>
#include <zstd.h>
#include <nlohmann/json.hpp>
#include "bench/memcpy_baseline.h"

#include "baker/bake/export_options.h"
#include "baker/bake/preview.h"
#include "baker/mesh/adjacency.h"
#include "baker/mesh/mesh.h"
#include "baker/mesh/normals.h"
#include "formats/gltf/gltf_writer.h"
#include "formats/io/atomic_file.h"
#include "formats/pack/pack_chunks.h"
#include "formats/pack/pack_reader.h"
#include "formats/pack/pack_writer.h"
#include "packer/pack_builder.h"
#include "packer/program_static.h"

namespace {

using kiln::GeoBuffer;
using kiln::GeoCompression;
using kiln::Mesh;

constexpr int kGrid = 316;

const Mesh& bumpy_grid() {
  static const Mesh mesh = [] {
    Mesh m;
    const int n = kGrid;
    const float pi = std::numbers::pi_v<float>;
    for (int j = 0; j <= n; ++j)
      for (int i = 0; i <= n; ++i) {
        const float u = float(i) / float(n), v = float(j) / float(n);
        const float y = 0.04f * std::sin(6.0f * pi * u) * std::cos(4.0f * pi * v) +
                        0.02f * std::sin(14.0f * pi * (u + v));
        m.positions.push_back(glm::vec3(u - 0.5f, y, v - 0.5f));
      }
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        const uint32_t a = uint32_t(j * (n + 1) + i), up = uint32_t(n + 1);
        // Counter-clockwise seen from +Y: a, +Z, +X+Z, +X.
        for (uint32_t c : {a, a + up, a + up + 1, a + 1}) {
          m.corner_vertex.push_back(c);
          const glm::vec3 p = m.positions[c];
          m.corner_uv0.push_back(glm::vec2(p.x + 0.5f, p.z + 0.5f));
        }
        m.face_begin.push_back(uint32_t(m.corner_vertex.size()));
      }
    m.face_material.assign(m.face_count(), 0);
    kiln::NormalOptions normals;
    normals.smoothing_angle_degrees = 180.0f;
    m.corner_normal = kiln::smooth_corner_normals(m, kiln::build_adjacency(m), normals);
    return m;
  }();
  return mesh;
}

// The static GeoBuffer kiln stores: unorm16 positions, oct16 normals, float16 UVs.
const GeoBuffer& quantised_geobuffer() {
  static const GeoBuffer gb = [] {
    kiln::ProgramOptions o;
    o.attributes = {"position", "normal", "uv0"};
    o.position = kiln::PositionStorage::unorm16;
    o.normal = kiln::NormalStorage::oct16;
    o.uv = kiln::UvStorage::float16;
    std::vector<GeoBuffer> gbs = kiln::build_static(bumpy_grid(), o);
    return gbs.at(0);
  }();
  return gb;
}

const char* codec_name(GeoCompression c) {
  switch (c) {
    case GeoCompression::none:
      return "none";
    case GeoCompression::zstd:
      return "zstd";
    case GeoCompression::meshopt:
      return "meshopt";
    case GeoCompression::meshopt_zstd:
      return "meshopt_zstd";
    case GeoCompression::draco:
      return "draco";
  }
  return "?";
}

// A pack holding the quantised GeoBuffer stored with `compression` (pack
// level max), and the index of its GeoBuffer chunk.
struct GridPack {
  std::vector<uint8_t> bytes;
  size_t chunk = 0;
};

const GridPack& grid_pack(GeoCompression compression) {
  static GridPack packs[int(GeoCompression::draco) + 1];
  GridPack& p = packs[int(compression)];
  if (p.bytes.empty()) {
    kiln::PackMeshExport e{"grid", "static", {quantised_geobuffer()}, {nullptr}, compression};
    // At max, as the figures of docs/pack-performance.md were measured.
    p.bytes = kiln::build_pack(kiln::assemble_pack("bench", {e}, {}), nullptr, nullptr,
                               kiln::PackLevel::Max);
    const kiln::PackReader r{std::span<const uint8_t>(p.bytes)};
    p.chunk = r.find("geo/grid/0").value();
  }
  return p;
}

uint64_t raw_bytes(const GeoBuffer& gb) {
  return gb.vertices.size() + gb.indices.size();
}

// gltfpack's geometry bytes for the same mesh, or why there are none.
struct GltfpackSize {
  uint64_t geometry = 0;  // compressed bufferViews used by the mesh's accessors
  uint64_t bin = 0;       // the GLB's BIN chunk
  uint64_t bin_zstd = 0;  // the BIN chunk as one zstd frame at the pack's level
  std::string error;
};

GltfpackSize failed(std::string why) {
  GltfpackSize s;
  s.error = std::move(why);
  return s;
}

std::optional<std::vector<uint8_t>> read_file(const std::filesystem::path& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return std::nullopt;
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(f), {});
}

uint32_t u32_at(const std::vector<uint8_t>& b, size_t at) {
  uint32_t v = 0;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}

// The float32 mesh as one glTF primitive in grid order: each vertex once
// (with 180-degree smoothing and continuous UVs all corners of a vertex agree),
// each quad as triangles (a, b, c), (a, c, d).
kiln::GltfDocument grid_order_scene() {
  const Mesh& m = bumpy_grid();
  kiln::GltfPrimitive prim;
  prim.positions = m.positions;
  prim.normals.resize(m.vertex_count());
  prim.uv0.resize(m.vertex_count());
  for (size_t c = 0; c < m.corner_count(); ++c) {
    prim.normals[m.corner_vertex[c]] = m.corner_normal[c];
    prim.uv0[m.corner_vertex[c]] = m.corner_uv0[c];
  }
  for (size_t f = 0; f < m.face_count(); ++f) {
    const uint32_t* q = m.corner_vertex.data() + m.face_begin[f];
    for (uint32_t v : {q[0], q[1], q[2], q[0], q[2], q[3]}) prim.indices.push_back(v);
  }
  kiln::GltfDocument doc;
  doc.nodes.push_back({"grid", 0, nullptr});
  doc.meshes.push_back({"grid", {std::move(prim)}, nullptr});
  return doc;
}

// The float32 static GeoBuffer (kiln's vertex cache and fetch order) as its preview.
kiln::GltfDocument static_order_scene() {
  kiln::ProgramOptions float32;
  kiln::use_float32_storage(float32);
  const std::vector<kiln::GeoBuffer> geobuffers = kiln::build_static(bumpy_grid(), float32);
  kiln::GltfDocument doc;
  doc.nodes.push_back({"grid", 0, nullptr});
  doc.meshes.push_back(
      kiln::preview_gltf_mesh({"grid", "static", "grid", "", &geobuffers, {nullptr}, false}));
  return doc;
}

GltfpackSize measure_gltfpack(const kiln::GltfDocument& scene, const std::filesystem::path& dir) {
  GltfpackSize out;
  const std::string node = KILN_NODE, cli = KILN_GLTFPACK;
  if (node.empty()) return failed("node not found at configure time (apt-get install nodejs)");
  if (!std::filesystem::exists(cli))
    return failed("gltfpack not installed: run npm ci --prefix tests/tools (" + cli + ")");
  std::filesystem::create_directories(dir);
  const std::filesystem::path in = dir / "grid.glb", packed = dir / "grid-gltfpack.glb",
                              log = dir / "gltfpack.log";
  kiln::write_file_atomic(in, std::span<const uint8_t>(kiln::build_glb(scene)));
  const std::string cmd = "\"" + node + "\" \"" + cli + "\" -i \"" + in.string() + "\" -o \"" +
                          packed.string() + "\" -cc -kv -vp 16 -vn 16 -vt 16 > \"" + log.string() +
                          "\" 2>&1";
  if (std::system(cmd.c_str()) != 0) {
    const std::optional<std::vector<uint8_t>> text = read_file(log);
    const size_t shown = text ? std::min<size_t>(text->size(), 400) : 0;
    return failed("gltfpack failed (" + cmd +
                  "): " + (text ? std::string(text->begin(), text->begin() + shown) : "no output"));
  }
  const std::optional<std::vector<uint8_t>> glb = read_file(packed);
  if (!glb || glb->size() < 20 || u32_at(*glb, 0) != 0x46546C67u)
    return failed("gltfpack wrote no GLB at " + packed.string());
  const uint32_t json_len = u32_at(*glb, 12);
  if (size_t(20) + json_len + 8 <= glb->size()) {
    out.bin = std::min<uint64_t>(u32_at(*glb, 20 + json_len), glb->size() - 28 - json_len);
    std::vector<uint8_t> z(ZSTD_compressBound(out.bin));
    const size_t n = ZSTD_compress(z.data(), z.size(), glb->data() + 28 + json_len, out.bin,
                                   kiln::kPackZstdLevel);
    if (!ZSTD_isError(n)) out.bin_zstd = n;
  }
  const nlohmann::json doc = nlohmann::json::parse(glb->begin() + 20, glb->begin() + 20 + json_len);
  std::set<size_t> views;
  for (const auto& mesh : doc.at("meshes"))
    for (const auto& prim : mesh.at("primitives")) {
      std::vector<size_t> accessors;
      for (const char* semantic : {"POSITION", "NORMAL", "TEXCOORD_0"})
        if (!prim.at("attributes").contains(semantic))
          return failed(std::string("gltfpack dropped ") + semantic + " (" + cmd + ")");
      for (const auto& [name, a] : prim.at("attributes").items())
        accessors.push_back(a.get<size_t>());
      if (prim.contains("indices")) accessors.push_back(prim["indices"].get<size_t>());
      for (size_t a : accessors)
        views.insert(doc.at("accessors").at(a).at("bufferView").get<size_t>());
    }
  for (size_t v : views) {
    const nlohmann::json& view = doc.at("bufferViews").at(v);
    uint64_t bytes = view.at("byteLength");
    for (const char* ext : {"EXT_meshopt_compression", "KHR_meshopt_compression"})
      if (view.contains("extensions") && view["extensions"].contains(ext))
        bytes = view["extensions"][ext].at("byteLength");
    out.geometry += bytes;
  }
  return out;
}

// gltfpack on both inputs, once per process.
struct GltfpackSizes {
  GltfpackSize grid_order, static_order;
};

const GltfpackSizes& gltfpack_sizes() {
  static const GltfpackSizes s = [] {
    const std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("kiln_pack_bench_" + std::to_string(getpid()));
    GltfpackSizes r{measure_gltfpack(grid_order_scene(), dir),
                    measure_gltfpack(static_order_scene(), dir)};
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
    return r;
  }();
  return s;
}

void BM_PackSize(benchmark::State& state) {
  const auto compression = GeoCompression(state.range(0));
  const GridPack& p = grid_pack(compression);
  const kiln::PackReader r{std::span<const uint8_t>(p.bytes)};
  const GltfpackSize& g = gltfpack_sizes().grid_order;
  const GltfpackSize& g_static = gltfpack_sizes().static_order;
  if (!g.error.empty() || !g_static.error.empty()) {
    state.SkipWithError((g.error.empty() ? g_static.error : g.error).c_str());
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(r.chunk(p.chunk).stored_size);
  const double kiln_bytes = double(r.chunk(p.chunk).stored_size);
  state.counters["kiln_bytes"] = double(kiln_bytes);
  state.counters["gltfpack_bytes"] = double(g.geometry);
  state.counters["gltfpack_bin"] = double(g.bin);
  state.counters["gltfpack_bin_zstd"] = double(g.bin_zstd);
  state.counters["raw_bytes"] = double(raw_bytes(quantised_geobuffer()));
  state.counters["x_gltfpack"] = kiln_bytes / double(g.geometry);
  state.counters["gltfpack_static_order"] = double(g_static.geometry);
  state.SetLabel(std::string(codec_name(compression)) + " stored as " +
                 kiln::codec_name(r.chunk(p.chunk).codec));
}
BENCHMARK(BM_PackSize)
    ->ArgName("codec")
    ->Arg(int(GeoCompression::none))
    ->Arg(int(GeoCompression::zstd))
    ->Arg(int(GeoCompression::meshopt))
    ->Arg(int(GeoCompression::meshopt_zstd))
    ->Arg(int(GeoCompression::draco))
    ->Iterations(1);

// The pack of an export of the grid declared with `vertex` and `compression`
// (null: absent), through the same option reader as a bake.
struct ExportPack {
  std::vector<uint8_t> bytes;
  size_t chunk = 0;
  std::string layout;  // "position:unorm16x4 normal:snorm16x2 ..."
  uint64_t stored_size() const {
    return kiln::PackReader{std::span<const uint8_t>(bytes)}.chunk(chunk).stored_size;
  }
};

ExportPack export_pack(const nlohmann::json& vertex, const nlohmann::json& compression) {
  kiln::ExportDecl x;
  x.name = "grid";
  x.mesh = "grid";
  x.vertex = vertex;
  x.compression = compression;
  kiln::JsonDocument doc;
  kiln::Diagnostics diags;
  kiln::ExportOptions o;
  if (!kiln::read_export_options(x, doc, diags, o)) throw std::logic_error("export options");
  std::vector<GeoBuffer> gbs = kiln::build_program(bumpy_grid(), o.program);
  ExportPack d;
  for (const kiln::VertexAttribute& a : gbs.at(0).layout.attributes)
    d.layout += (d.layout.empty() ? "" : " ") + a.semantic + ":" +
                kiln::attribute_format_name(kiln::AttributeFormat(a.format));
  kiln::PackMeshExport e{"grid", "static", std::move(gbs), {nullptr}, o.compression};
  d.bytes = kiln::build_pack(kiln::assemble_pack("bench", {e}, {}));
  const kiln::PackReader r{std::span<const uint8_t>(d.bytes)};
  d.chunk = r.find("geo/grid/0").value();
  return d;
}

// BM_PackSize for an export that sets nothing: counters `kiln_bytes`,
// `gltfpack_bytes`, `x_gltfpack` (target <= 0.9), `x_explicit` = kiln_bytes /
// the explicit compact meshopt_zstd pack's, and `x_float32_zstd` = the pack
// of {"vertex": {"precision": "float32"}, "compression": "zstd"} (kiln's
// defaults before they became compact) / kiln_bytes. The label gives the
// layout and codec the defaults chose.
void BM_PackSizeDefaults(benchmark::State& state) {
  static const ExportPack defaults = export_pack(nullptr, nullptr);
  static const ExportPack float32 = export_pack({{"precision", "float32"}}, "zstd");
  const kiln::PackReader r{std::span<const uint8_t>(defaults.bytes)};
  const GltfpackSize& g = gltfpack_sizes().grid_order;
  if (!g.error.empty()) {
    state.SkipWithError(g.error.c_str());
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(r.chunk(defaults.chunk).stored_size);
  const GridPack& explicit_pack = grid_pack(GeoCompression::meshopt_zstd);
  const kiln::PackReader e{std::span<const uint8_t>(explicit_pack.bytes)};
  const double kiln_bytes = double(defaults.stored_size());
  state.counters["kiln_bytes"] = kiln_bytes;
  state.counters["gltfpack_bytes"] = double(g.geometry);
  state.counters["x_gltfpack"] = kiln_bytes / double(g.geometry);
  state.counters["x_explicit"] = kiln_bytes / double(e.chunk(explicit_pack.chunk).stored_size);
  state.counters["float32_zstd_bytes"] = double(float32.stored_size());
  state.counters["x_float32_zstd"] = double(float32.stored_size()) / kiln_bytes;
  state.SetLabel(defaults.layout + " stored as " + kiln::codec_name(r.chunk(defaults.chunk).codec));
}
BENCHMARK(BM_PackSizeDefaults)->Iterations(1);

using kiln::bench::memcpy_seconds;

void BM_PackDecode(benchmark::State& state) {
  const auto compression = GeoCompression(state.range(0));
  const GridPack& p = grid_pack(compression);
  const kiln::PackReader r{std::span<const uint8_t>(p.bytes)};
  const double bytes = double(raw_bytes(quantised_geobuffer()));
  const double baseline = memcpy_seconds(size_t(bytes));
  benchmark::DoNotOptimize(r.decode(p.chunk).data());  // warm-up
  for (auto _ : state) {
    std::vector<uint8_t> out = r.decode(p.chunk);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["GB/s"] =
      benchmark::Counter(bytes * double(state.iterations()) / 1e9, benchmark::Counter::kIsRate);
  state.counters["x_memcpy"] =
      benchmark::Counter(baseline * double(state.iterations()), benchmark::Counter::kIsRate);
  state.SetLabel(std::string(codec_name(compression)) + " stored as " +
                 kiln::codec_name(r.chunk(p.chunk).codec));
}
BENCHMARK(BM_PackDecode)
    ->ArgName("codec")
    ->Arg(int(GeoCompression::none))
    ->Arg(int(GeoCompression::zstd))
    ->Arg(int(GeoCompression::meshopt))
    ->Arg(int(GeoCompression::meshopt_zstd))
    ->Arg(int(GeoCompression::draco))
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

}  // namespace

namespace {

// What the zstd stage of BM_PackDecode costs on its own: ZSTD_decompressDCtx
// of the chunk's stored frame into a kept buffer (no checksum, no stream, no
// meshopt stage). Counter `GB/s` of the frame's decompressed bytes (the whole
// chunk for zstd, the meshopt-coded bytes for meshopt_zstd), `x_memcpy` (memcpy time / decode time)
// as in BM_PackDecode over the same bytes.
void BM_PackZstdFrame(benchmark::State& state) {
  const auto compression = GeoCompression(state.range(0));
  const GridPack& p = grid_pack(compression);
  const kiln::PackReader r{std::span<const uint8_t>(p.bytes)};
  const std::span<const uint8_t> stored = r.stored(p.chunk);
  const unsigned long long size = ZSTD_getFrameContentSize(stored.data(), stored.size());
  if (size == ZSTD_CONTENTSIZE_ERROR || size == ZSTD_CONTENTSIZE_UNKNOWN) {
    state.SkipWithError("the chunk is not one zstd frame with its size");
    return;
  }
  std::vector<uint8_t> out(size);
  ZSTD_DCtx* dctx = ZSTD_createDCtx();
  const double baseline = memcpy_seconds(out.size());
  ZSTD_decompressDCtx(dctx, out.data(), out.size(), stored.data(), stored.size());  // warm-up
  for (auto _ : state) {
    const size_t n =
        ZSTD_decompressDCtx(dctx, out.data(), out.size(), stored.data(), stored.size());
    benchmark::DoNotOptimize(n);
    benchmark::DoNotOptimize(out.data());
  }
  ZSTD_freeDCtx(dctx);
  state.counters["GB/s"] = benchmark::Counter(double(out.size()) * double(state.iterations()) / 1e9,
                                              benchmark::Counter::kIsRate);
  state.counters["x_memcpy"] =
      benchmark::Counter(baseline * double(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["frame_bytes"] = double(out.size());
  state.SetLabel(codec_name(compression));
}
BENCHMARK(BM_PackZstdFrame)
    ->ArgName("codec")
    ->Arg(int(GeoCompression::zstd))
    ->Arg(int(GeoCompression::meshopt_zstd))
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

}  // namespace
