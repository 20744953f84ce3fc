// Occlusion queries against triangulated meshes through Embree.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <embree3/rtcore.h>
#include <glm/glm.hpp>

#include "baker/mesh/mesh.h"

namespace kiln {

// The process-wide Embree device, created on first use and kept until exit:
// creating a device costs milliseconds and spins up its own state, which a
// bake running many ops should pay once. Thread-safe.
RTCDevice ray_device();

// Throws std::runtime_error with Embree's message when the device has recorded
// an error since the last check; `what` says which call it was.
void check_ray_device(const char* what);

// An occlusion ray origin + t * dir, t in [tnear, tfar], with every mask bit
// set; `id` is free for the caller.
RTCRay occlusion_ray(glm::vec3 origin, glm::vec3 dir, float tnear, float tfar, unsigned id = 0);

// A ray's first hit: mesh `mesh` of the scene's list, its face `face`, and
// the triangle of that face's corners `corners` (absolute corner indices)
// at barycentric weights `weights` (summing to 1, one per corner).
struct RayHit {
  float t = 0.0f;
  uint32_t mesh = 0;
  uint32_t face = 0;
  glm::uvec3 corners{0};
  glm::vec3 weights{0.0f};
};

// An intersection ray with no hit recorded yet (geomID invalid); see
// occlusion_ray.
RTCRayHit intersection_ray(glm::vec3 origin, glm::vec3 dir, float tnear, float tfar,
                           unsigned id = 0);

// One committed Embree scene of every face of the given meshes, triangulated
// (triangulate_face); built once in the constructor, read-only afterwards and
// safe to query from many threads. Faces without area never hit.
class RayScene {
 public:
  explicit RayScene(const std::vector<const Mesh*>& meshes);
  ~RayScene();
  RayScene(const RayScene&) = delete;
  RayScene& operator=(const RayScene&) = delete;

  RTCScene handle() const { return scene_; }

  // Whether the segment origin + t * dir, t in [tnear, tfar], hits a triangle.
  bool occluded(glm::vec3 origin, glm::vec3 dir, float tnear, float tfar) const;

  // Occlusion of a stream of rays in one call (rtcOccluded1M); each occluded
  // ray's tfar becomes -inf. `coherent` when the rays share an origin.
  void occluded(RTCRay* rays, size_t count, bool coherent) const;

  // The first hit of the segment origin + t * dir, t in [tnear, tfar], if any.
  bool intersect(glm::vec3 origin, glm::vec3 dir, float tnear, float tfar, RayHit& hit) const;

  // First hits of a stream of rays in one call (rtcIntersect1M); rays that
  // hit get their hit fields set (geomID valid), see hit_of.
  void intersect(RTCRayHit* rays, size_t count, bool coherent) const;

  // The RayHit a stream ray found; only for rays whose geomID is valid.
  RayHit hit_of(const RTCRayHit& ray) const;

 private:
  // Per attached geometry: the mesh it came from, and per triangle its face
  // and absolute corners, to map Embree's primitive IDs back.
  struct Triangles {
    uint32_t mesh = 0;
    std::vector<uint32_t> face;
    std::vector<uint32_t> corners;  // 3 per triangle
  };
  RTCScene scene_ = nullptr;
  std::vector<Triangles> geometries_;
};

}  // namespace kiln
