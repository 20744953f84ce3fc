// Typed indices into a Mesh's arrays, so that a vertex index cannot be passed
// where a face or half-edge (= corner) index is expected.
#pragma once

#include <compare>
#include <cstdint>

namespace kiln {

// The "no element" index: a missing opposite half-edge, an unused vertex, a
// dropped element in a remap.
inline constexpr uint32_t kInvalid = UINT32_MAX;

template <class Tag>
struct TypedId {
  uint32_t idx = kInvalid;

  constexpr bool valid() const { return idx != kInvalid; }
  constexpr auto operator<=>(const TypedId&) const = default;
};

struct VertexTag {};
struct FaceTag {};
struct HalfEdgeTag {};

using VertexId = TypedId<VertexTag>;
using FaceId = TypedId<FaceTag>;
// A half-edge is a corner: corner c runs from its vertex to the next corner's.
using HalfEdgeId = TypedId<HalfEdgeTag>;

}  // namespace kiln
