// The `outlines` and `finns` mesh-preparation programs: every unique edge of
// a mesh with the normals of the faces beside it, for silhouette lines and
// fins drawn by a shader.
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include "baker/mesh/adjacency.h"
#include "baker/mesh/mesh.h"
#include "packer/geobuffer.h"
#include "packer/programs.h"

namespace kiln {

// The edges of each material slot: an edge belongs to every slot that has a
// face using it. Edges keep adjacency edge order (ascending (lower vertex,
// higher vertex)); slots are ascending and only those with faces appear.
std::map<uint32_t, std::vector<uint32_t>> edges_by_slot(const Mesh& mesh, const Adjacency& adj);

// One GeoBuffer per material slot with faces, in slot order, primitive Lines,
// two vertices per edge of the slot (edges_by_slot order): vertex 2k is the
// edge's lower-index mesh vertex, 2k + 1 the higher one; own indices 2k, 2k + 1.
// Layout (float32, 40 bytes): position (xyz), face_normal0, face_normal1 (unit
// normals of the edge's first two faces in corner order, over the whole mesh;
// both the one face's normal on a boundary edge), edge_flags (0 between two
// faces, 1 on a boundary edge, 2 on a non-manifold edge). A shader keeps an
// edge as a silhouette where dot(face_normal0, view) and dot(face_normal1,
// view) differ in sign. Throws std::runtime_error on an inconsistent mesh.
std::vector<GeoBuffer> build_outlines(const Mesh& mesh, const ProgramOptions& options);

// The outlines records plus vertex_normal (float32 xyz, 52-byte vertices):
// the angle-weighted smooth normal at that end of the edge (the normal of the
// smooth fan around that vertex that holds the edge's first face), for fins
// to extrude along.
std::vector<GeoBuffer> build_finns(const Mesh& mesh, const ProgramOptions& options);

}  // namespace kiln
