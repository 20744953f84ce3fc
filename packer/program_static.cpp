#include "packer/program_static.h"

#include "baker/mesh/face_geometry.h"
#include "baker/mesh/triangulate.h"

#include <algorithm>
#include <cstring>
#include <map>
#include <stdexcept>

#include <meshoptimizer.h>

#include "packer/surface_attributes.h"
#include "packer/vertex_layout.h"

namespace kiln {

namespace {

struct Corner {
  uint32_t corner;
  glm::vec3 flat_normal;
};

// Interleaved element bytes, one array per stream.
struct StreamBytes {
  VertexLayout layout;
  std::vector<uint8_t> bytes;
};

void remap_stream(StreamBytes& s, size_t count, size_t new_count, const unsigned int* remap) {
  std::vector<uint8_t> out(new_count * s.layout.stride);
  meshopt_remapVertexBuffer(out.data(), s.bytes.data(), count, s.layout.stride, remap);
  s.bytes = std::move(out);
}

GeoBuffer build_slot(const Mesh& mesh, uint32_t slot, const std::vector<uint32_t>& faces,
                     const std::vector<std::string>& attributes, const ProgramOptions& options,
                     bool dynamic) {
  const char* program = dynamic ? "dynamic" : "static";
  // Unindexed triangle corners. Faces go through triangulate_face, which fans
  // convex faces from their first corner and ear-clips the rest, so a
  // non-convex polygon is covered exactly once.
  std::vector<Corner> corners;
  const bool flat = mesh.corner_normal.empty();
  for (uint32_t f : faces) {
    const uint32_t begin = mesh.face_begin[f];
    const glm::vec3 n = flat ? face_normal(mesh, f) : glm::vec3(0.0f);
    if (mesh.face_size(f) == 3) {
      for (uint32_t i = 0; i < 3; ++i) corners.push_back({begin + i, n});
      continue;
    }
    for (uint32_t i : triangulate_face(mesh, f)) corners.push_back({begin + i, n});
  }
  const size_t index_count = corners.size();
  if (index_count > UINT32_MAX)
    throw std::runtime_error(std::string(program) + ": material slot " + std::to_string(slot) +
                             " has " + std::to_string(index_count / 3) +
                             " triangles, too many for one GeoBuffer");

  GeoBuffer geo;
  geo.program = program;
  geo.material = slot;
  geo.primitive = Primitive::Triangles;
  geo.dynamic = dynamic;
  if (options.position == PositionStorage::unorm16) {
    glm::vec3 lo = mesh.positions[mesh.corner_vertex[corners[0].corner]], hi = lo;
    for (const Corner& c : corners) {
      lo = glm::min(lo, mesh.positions[mesh.corner_vertex[c.corner]]);
      hi = glm::max(hi, mesh.positions[mesh.corner_vertex[c.corner]]);
    }
    geo.position_decode = position_decode_for(lo, hi);
  }

  std::vector<StreamBytes> streams;
  if (dynamic) {
    std::vector<std::string> rest;
    const std::string position(surface_name(Surface::position));
    for (const std::string& a : attributes)
      if (a != position) rest.push_back(a);
    streams.push_back({make_vertex_layout({position}, options), {}});
    if (!rest.empty()) streams.push_back({make_vertex_layout(rest, options), {}});
  } else {
    streams.push_back({make_vertex_layout(attributes, options), {}});
  }
  for (StreamBytes& s : streams) {
    const uint32_t stride = s.layout.stride;
    s.bytes.resize(index_count * stride);
    for (size_t i = 0; i < index_count; ++i)
      write_vertex(s.layout, corner_values(mesh, corners[i].corner, corners[i].flat_normal),
                   geo.position_decode, s.bytes.data() + i * stride);
  }

  // Deduplication on the quantised bytes of every stream together.
  std::vector<meshopt_Stream> ms;
  for (const StreamBytes& s : streams)
    ms.push_back({s.bytes.data(), s.layout.stride, s.layout.stride});
  std::vector<unsigned int> remap(index_count);
  const size_t vertex_count = meshopt_generateVertexRemapMulti(remap.data(), nullptr, index_count,
                                                               index_count, ms.data(), ms.size());
  for (StreamBytes& s : streams) remap_stream(s, index_count, vertex_count, remap.data());
  std::vector<unsigned int> indices(index_count);
  meshopt_remapIndexBuffer(indices.data(), nullptr, index_count, remap.data());
  meshopt_optimizeVertexCache(indices.data(), indices.data(), index_count, vertex_count);
  std::vector<unsigned int> fetch(vertex_count);
  meshopt_optimizeVertexFetchRemap(fetch.data(), indices.data(), index_count, vertex_count);
  meshopt_remapIndexBuffer(indices.data(), indices.data(), index_count, fetch.data());
  for (StreamBytes& s : streams) remap_stream(s, vertex_count, vertex_count, fetch.data());
  // Each triangle's corners in the rotation meshoptimizer's index codec
  // restores (same triangles, same winding), so that the meshopt pack codecs
  // can store these indices with it.
  if (index_count > 0) {
    std::vector<unsigned char> enc(meshopt_encodeIndexBufferBound(index_count, vertex_count));
    enc.resize(meshopt_encodeIndexBuffer(enc.data(), enc.size(), indices.data(), index_count));
    std::vector<unsigned int> back(index_count);
    if (!enc.empty() &&
        meshopt_decodeIndexBuffer(back.data(), index_count, 4, enc.data(), enc.size()) == 0)
      indices = std::move(back);
  }

  geo.layout = streams[0].layout;
  geo.vertex_count = uint32_t(vertex_count);
  geo.vertices = std::move(streams[0].bytes);
  if (streams.size() > 1)
    geo.streams.push_back(
        {"attributes", streams[1].layout, uint32_t(vertex_count), std::move(streams[1].bytes)});
  // 65535 and not 65536: index 0xFFFF stays free for primitive restart.
  geo.index_size = vertex_count <= 65535 ? 2 : 4;
  geo.index_count = uint32_t(index_count);
  geo.indices.resize(index_count * geo.index_size);
  if (geo.index_size == 2) {
    for (size_t i = 0; i < index_count; ++i) {
      const uint16_t v = uint16_t(indices[i]);
      std::memcpy(geo.indices.data() + 2 * i, &v, 2);
    }
  } else {
    std::memcpy(geo.indices.data(), indices.data(), index_count * 4);
  }

  // Bounds of the positions as a GPU decodes them.
  const uint32_t stride = geo.layout.stride;
  for (size_t v = 0; v < vertex_count; ++v) {
    const glm::vec3 p(read_attribute(geo.layout, geo.vertices.data() + v * stride, "position",
                                     geo.position_decode));
    geo.bounds_min = v == 0 ? p : glm::min(geo.bounds_min, p);
    geo.bounds_max = v == 0 ? p : glm::max(geo.bounds_max, p);
  }
  return geo;
}

std::vector<GeoBuffer> build(const Mesh& mesh, const ProgramOptions& options, bool dynamic) {
  const std::string program = dynamic ? "dynamic" : "static";
  if (std::string why = mesh_consistency_error(mesh); !why.empty())
    throw std::runtime_error(program + ": inconsistent mesh: " + why);
  const std::vector<std::string> attributes = vertex_attributes(options, mesh);
  if (std::find(attributes.begin(), attributes.end(), surface_name(Surface::position)) ==
      attributes.end())
    throw std::runtime_error(program + ": the vertex attributes must include position");
  try {
    make_vertex_layout(attributes, options);  // reports bad attribute lists up front
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(program + ": " + e.what());
  }

  // Faces per material slot, in face order; the map keeps slots ascending
  // without allocating for slot numbers that are never used.
  std::map<uint32_t, std::vector<uint32_t>> slots;
  for (size_t f = 0; f < mesh.face_count(); ++f)
    slots[mesh.face_material[f]].push_back(uint32_t(f));

  std::vector<GeoBuffer> out;
  out.reserve(slots.size());
  for (const auto& [slot, faces] : slots)
    out.push_back(build_slot(mesh, slot, faces, attributes, options, dynamic));
  return out;
}

}  // namespace

std::vector<GeoBuffer> build_static(const Mesh& mesh, const ProgramOptions& options) {
  return build(mesh, options, false);
}

std::vector<GeoBuffer> build_static(const Mesh& mesh) {
  return build_static(mesh, ProgramOptions{});
}

std::vector<GeoBuffer> build_dynamic(const Mesh& mesh, const ProgramOptions& options) {
  return build(mesh, options, true);
}

}  // namespace kiln
