#include "packer/program_edges.h"

#include <algorithm>
#include <bit>
#include <cstring>
#include <numeric>
#include <stdexcept>
#include <string>

#include "baker/mesh/face_geometry.h"
#include "baker/mesh/mesh_ids.h"
#include "baker/mesh/normals.h"

namespace kiln {

// Vertex and index bytes are little-endian in a GeoBuffer; they are written
// here by copying host values.
static_assert(std::endian::native == std::endian::little);

namespace {

// What a slot's edge writes: the two ends and the first two corners using it.
struct EdgeFaces {
  uint32_t first = kInvalid;   // lowest-index corner on the edge
  uint32_t second = kInvalid;  // next corner on the edge, kInvalid on a boundary
  float flags = 0.0f;          // 0 manifold, 1 boundary, 2 non-manifold
};

// Per edge: its first two corners (corner order) and its flag.
std::vector<EdgeFaces> edge_faces(const Mesh& mesh, const Adjacency& adj) {
  std::vector<EdgeFaces> out(adj.edge_count());
  for (size_t e = 0; e < out.size(); ++e) out[e].first = adj.edge_corner[e];
  for (uint32_t c = 0; c < mesh.corner_count(); ++c) {
    EdgeFaces& ef = out[adj.corner_edge[c]];
    if (c != ef.first && ef.second == kInvalid) ef.second = c;
  }
  for (size_t e = 0; e < out.size(); ++e) {
    const uint32_t uses = adj.edge_uses[e];
    if (uses == 1)
      out[e].flags = 1.0f;
    else if (uses == 2 && adj.opposite[out[e].first] != kInvalid)
      out[e].flags = 0.0f;
    else
      out[e].flags = 2.0f;
  }
  return out;
}

void append(std::vector<uint8_t>& out, const glm::vec3& v) {
  const size_t at = out.size();
  out.resize(at + 12);
  std::memcpy(out.data() + at, &v[0], 12);
}

void append(std::vector<uint8_t>& out, float v) {
  const size_t at = out.size();
  out.resize(at + 4);
  std::memcpy(out.data() + at, &v, 4);
}

GeoBuffer build_edges(const Mesh& mesh, const char* program, bool with_vertex_normals,
                      uint32_t slot, const std::vector<uint32_t>& edges, const Adjacency& adj,
                      const std::vector<EdgeFaces>& faces_of_edge,
                      const std::vector<glm::vec3>& face_normals,
                      const std::vector<glm::vec3>& corner_normals) {
  if (edges.size() > UINT32_MAX / 2)
    throw std::runtime_error(std::string(program) + ": material slot " + std::to_string(slot) +
                             " has " + std::to_string(edges.size()) +
                             " edges, too many for one GeoBuffer");
  GeoBuffer geo;
  geo.program = program;
  geo.material = slot;
  geo.primitive = Primitive::Lines;
  geo.layout.attributes = {{"position", VertexFormat::Float32x3, 0},
                           {"face_normal0", VertexFormat::Float32x3, 12},
                           {"face_normal1", VertexFormat::Float32x3, 24},
                           {"edge_flags", VertexFormat::Float32x1, 36}};
  geo.layout.stride = 40;
  if (with_vertex_normals) {
    geo.layout.attributes.push_back({"vertex_normal", VertexFormat::Float32x3, 40});
    geo.layout.stride = 52;
  }
  geo.vertex_count = uint32_t(2 * edges.size());
  geo.vertices.reserve(size_t(geo.vertex_count) * geo.layout.stride);
  geo.bounds_min = glm::vec3(0.0f);
  geo.bounds_max = glm::vec3(0.0f);
  bool first_point = true;
  for (uint32_t e : edges) {
    const EdgeFaces& ef = faces_of_edge[e];
    uint32_t ends[2];
    edge_vertices(mesh, adj, e, ends[0], ends[1]);
    const uint32_t f0 = adj.corner_face[ef.first];
    const glm::vec3& n0 = face_normals[f0];
    const glm::vec3& n1 = ef.second == kInvalid ? n0 : face_normals[adj.corner_face[ef.second]];
    for (uint32_t v : ends) {
      const glm::vec3& p = mesh.positions[v];
      append(geo.vertices, p);
      append(geo.vertices, n0);
      append(geo.vertices, n1);
      append(geo.vertices, ef.flags);
      if (with_vertex_normals) {
        // The corner of this end in the first face: the edge's first corner
        // starts at one end and its successor sits on the other.
        const uint32_t c =
            mesh.corner_vertex[ef.first] == v ? ef.first : next_corner(mesh, adj, ef.first);
        const glm::vec3& n = corner_normals[c];
        // A fan whose face normals cancel has no smooth normal; its first
        // face's stands in, so fins never extrude along zero.
        append(geo.vertices, glm::dot(n, n) > 0.25f ? n : n0);
      }
      if (first_point) {
        geo.bounds_min = geo.bounds_max = p;
        first_point = false;
      }
      geo.bounds_min = glm::min(geo.bounds_min, p);
      geo.bounds_max = glm::max(geo.bounds_max, p);
    }
  }
  // 65535 and not 65536: index 0xFFFF stays free for primitive restart.
  geo.index_source = IndexSource::Own;
  geo.index_size = geo.vertex_count <= 65535 ? 2 : 4;
  geo.index_count = geo.vertex_count;
  geo.indices.resize(size_t(geo.index_count) * geo.index_size);
  for (uint32_t i = 0; i < geo.index_count; ++i) {
    if (geo.index_size == 2) {
      const uint16_t v = uint16_t(i);
      std::memcpy(geo.indices.data() + 2 * size_t(i), &v, 2);
    } else {
      std::memcpy(geo.indices.data() + 4 * size_t(i), &i, 4);
    }
  }
  return geo;
}

std::vector<GeoBuffer> build_edge_program(const Mesh& mesh, const char* program,
                                          bool with_vertex_normals) {
  if (std::string why = mesh_consistency_error(mesh); !why.empty())
    throw std::runtime_error(std::string(program) + ": inconsistent mesh: " + why);
  const Adjacency adj = build_adjacency(mesh);
  const std::vector<EdgeFaces> faces_of_edge = edge_faces(mesh, adj);
  std::vector<glm::vec3> face_normals(mesh.face_count());
  for (size_t f = 0; f < mesh.face_count(); ++f) face_normals[f] = face_normal(mesh, f);
  std::vector<glm::vec3> corner_normals;
  if (with_vertex_normals) {
    NormalOptions smooth;
    smooth.smoothing_angle_degrees = 180.0f;
    smooth.split_creases = false;
    smooth_corner_normals(mesh, adj, smooth, corner_normals);
  }
  std::vector<GeoBuffer> out;
  for (const auto& [slot, edges] : edges_by_slot(mesh, adj))
    out.push_back(build_edges(mesh, program, with_vertex_normals, slot, edges, adj, faces_of_edge,
                              face_normals, corner_normals));
  return out;
}

}  // namespace

std::map<uint32_t, std::vector<uint32_t>> edges_by_slot(const Mesh& mesh, const Adjacency& adj) {
  std::map<uint32_t, std::vector<uint32_t>> out;
  if (mesh.face_count() == 0) return out;
  const uint32_t first_slot = mesh.face_material[0];
  const bool one_slot = std::all_of(mesh.face_material.begin(), mesh.face_material.end(),
                                    [&](uint32_t slot) { return slot == first_slot; });
  if (one_slot) {
    std::vector<uint32_t>& edges = out[first_slot];
    edges.resize(adj.edge_count());
    std::iota(edges.begin(), edges.end(), 0u);
    return out;
  }
  // (slot, edge) of every corner, sorted and deduplicated: each slot's edges
  // come out ascending.
  std::vector<uint64_t> keys(mesh.corner_count());
  for (uint32_t c = 0; c < mesh.corner_count(); ++c)
    keys[c] = uint64_t(mesh.face_material[adj.corner_face[c]]) << 32 | adj.corner_edge[c];
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  for (uint64_t key : keys) out[uint32_t(key >> 32)].push_back(uint32_t(key));
  return out;
}

std::vector<GeoBuffer> build_outlines(const Mesh& mesh, const ProgramOptions&) {
  return build_edge_program(mesh, "outlines", false);
}

std::vector<GeoBuffer> build_finns(const Mesh& mesh, const ProgramOptions&) {
  return build_edge_program(mesh, "finns", true);
}

}  // namespace kiln
