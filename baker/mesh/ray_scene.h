// Occlusion queries against triangulated meshes through Embree.
#pragma once

#include <cstddef>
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

 private:
  RTCScene scene_ = nullptr;
};

}  // namespace kiln
