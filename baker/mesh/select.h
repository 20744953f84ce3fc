// Selections: which faces and vertices the next ops act on.
//
// The Mesh holds `face_selected` and `vertex_selected` (1 = selected; an empty
// array means nothing is selected). mesh.select always leaves them consistent:
// - selecting faces sets face_selected and makes vertex_selected exactly the
//   vertices of the selected faces (sync_selection_from_faces);
// - selecting vertices sets vertex_selected and makes face_selected exactly the
//   faces whose corners are all selected (sync_selection_from_vertices).
// Ops with a `selection` parameter (all/selected) move only selected vertices
// or change only selected faces; with `selected` on a mesh with nothing
// selected they change nothing.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "baker/mesh/mesh.h"

namespace kiln {

enum class SelectTarget { faces, vertices };
enum class SelectCombine { replace, add, subtract, intersect };

// One entry per vertex, 1 where selected (all zeros when vertex_selected is empty).
std::vector<uint8_t> selected_vertex_mask(const Mesh& mesh);

// One entry per face, 1 where selected (all zeros when face_selected is empty).
std::vector<uint8_t> selected_face_mask(const Mesh& mesh);

// True when any face or vertex is selected.
bool has_selection(const Mesh& mesh);

// The vertex mask an op with a `selection` parameter moves: all ones when
// `only_selected` is false, else selected_vertex_mask.
std::vector<uint8_t> vertex_mask_for(const Mesh& mesh, bool only_selected);

// The face mask an op with a `selection` parameter changes, like vertex_mask_for.
std::vector<uint8_t> face_mask_for(const Mesh& mesh, bool only_selected);

// Sets vertex_selected to the vertices of the selected faces (both arrays sized).
void sync_selection_from_faces(Mesh& mesh);

// Sets face_selected to the faces whose corners are all selected (both arrays sized).
void sync_selection_from_vertices(Mesh& mesh);

// Combines `mask` into the current selection of `target` by `how`, then syncs
// the other domain. mask has one entry per face or vertex of the target.
void apply_selection(Mesh& mesh, SelectTarget target, const std::vector<uint8_t>& mask,
                     SelectCombine how);

// Drops both selection arrays (nothing selected).
void clear_selection(Mesh& mesh);

// Faces whose centroid lies in the closed box [lo, hi]; vertices whose
// position does.
std::vector<uint8_t> faces_in_box(const Mesh& mesh, glm::vec3 lo, glm::vec3 hi);
std::vector<uint8_t> vertices_in_box(const Mesh& mesh, glm::vec3 lo, glm::vec3 hi);

// Faces whose centroid is at most `radius` from `center`; vertices likewise.
std::vector<uint8_t> faces_in_sphere(const Mesh& mesh, glm::vec3 center, float radius);
std::vector<uint8_t> vertices_in_sphere(const Mesh& mesh, glm::vec3 center, float radius);

// Faces whose unit normal is within `degrees` of `direction` (normalised; a
// zero direction selects nothing); vertices with any such adjacent face.
std::vector<uint8_t> faces_by_normal(const Mesh& mesh, glm::vec3 direction, float degrees);
std::vector<uint8_t> vertices_by_normal(const Mesh& mesh, glm::vec3 direction, float degrees);

// Each of `count` elements independently with probability percentage / 100,
// from SplitMix seeded by `seed` in element order: the same seed gives the same
// mask on every platform, and element i's draw does not depend on count.
std::vector<uint8_t> random_mask(size_t count, uint64_t seed, double percentage);

// Faces with material slot `slot`; vertices of such faces.
std::vector<uint8_t> faces_by_material(const Mesh& mesh, uint32_t slot);
std::vector<uint8_t> vertices_by_material(const Mesh& mesh, uint32_t slot);

// Grows a face mask by every face sharing a vertex with a selected face.
std::vector<uint8_t> grow_faces(const Mesh& mesh, const std::vector<uint8_t>& mask);
// Shrinks a face mask to the faces all of whose vertex-sharing neighbours are
// selected: the complement of grow_faces of the complement.
std::vector<uint8_t> shrink_faces(const Mesh& mesh, const std::vector<uint8_t>& mask);

// Grows a vertex mask by every vertex joined to a selected one by a face edge.
std::vector<uint8_t> grow_vertices(const Mesh& mesh, const std::vector<uint8_t>& mask);
// Shrinks a vertex mask to vertices all of whose edge neighbours are selected:
// the complement of grow_vertices of the complement.
std::vector<uint8_t> shrink_vertices(const Mesh& mesh, const std::vector<uint8_t>& mask);

// Removes the faces whose mask entry is non-zero and the vertices no face uses
// any more through compact_mesh (which also drops degenerate faces), keeping
// every attribute array and the creases in sync, and clears the selection.
// Returns the number of faces removed; when no entry is set the mesh is
// untouched.
size_t delete_faces(Mesh& mesh, const std::vector<uint8_t>& face_mask);

}  // namespace kiln
