#include "baker/mesh/ray_scene.h"

#include <cstdint>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "baker/mesh/triangulate.h"

namespace kiln {
namespace {

// Embree reports errors through a callback per device; the message of the
// last one is kept per thread, since builds and queries run on many.
thread_local std::string last_error;
thread_local RTCError last_code = RTC_ERROR_NONE;

void on_error(void*, RTCError code, const char* message) {
  last_code = code;
  last_error = message ? message : "unknown error";
}

const char* error_name(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE:
      return "no error";
    case RTC_ERROR_INVALID_ARGUMENT:
      return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION:
      return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY:
      return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU:
      return "unsupported CPU";
    case RTC_ERROR_CANCELLED:
      return "cancelled";
    default:
      return "unknown error";
  }
}

}  // namespace

RTCDevice ray_device() {
  // Never released: the device would outlive nothing useful at exit, and
  // releasing it during static destruction races with TBB's own teardown.
  static const RTCDevice device = [] {
    RTCDevice d = rtcNewDevice(nullptr);
    if (!d)
      throw std::runtime_error(std::string("Embree: cannot create a device: ") +
                               error_name(rtcGetDeviceError(nullptr)));
    rtcSetDeviceErrorFunction(d, on_error, nullptr);
    return d;
  }();
  return device;
}

void check_ray_device(const char* what) {
  const RTCError code = rtcGetDeviceError(ray_device());
  if (code == RTC_ERROR_NONE) return;
  std::string msg = std::string("Embree: ") + what + ": " + error_name(code);
  if (last_code != RTC_ERROR_NONE && !last_error.empty()) msg += ": " + last_error;
  last_code = RTC_ERROR_NONE;
  last_error.clear();
  throw std::runtime_error(msg);
}

RayScene::RayScene(const std::vector<const Mesh*>& meshes) {
  RTCDevice device = ray_device();
  check_ray_device("before building a scene");
  scene_ = rtcNewScene(device);
  if (!scene_) {
    check_ray_device("rtcNewScene");
    throw std::runtime_error("Embree: cannot create a scene");
  }
  // Robust: rays through shared edges and vertices must not slip through, or a
  // closed surface would leak light.
  rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
  // A bake casts tens of rays per triangle: the slower, tighter build pays.
  rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
  try {
    for (size_t m = 0; m < meshes.size(); ++m) {
      const Mesh* mesh = meshes[m];
      // First triangle of each face, so faces can be split in parallel.
      std::vector<size_t> first(mesh->face_count() + 1, 0);
      for (size_t f = 0; f < mesh->face_count(); ++f)
        first[f + 1] = first[f] + mesh->face_size(f) - 2;
      const size_t triangles = first.back();
      if (triangles == 0 || mesh->vertex_count() == 0) continue;
      if (mesh->vertex_count() > std::numeric_limits<uint32_t>::max() ||
          triangles > std::numeric_limits<uint32_t>::max())
        throw std::runtime_error("Embree: a mesh is too large for one geometry");
      RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
      if (!geom) {
        check_ray_device("rtcNewGeometry");
        throw std::runtime_error("Embree: cannot create a geometry");
      }
      auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0,
                                                             RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                             mesh->vertex_count()));
      auto* ib = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
          geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), triangles));
      if (!vb || !ib) {
        rtcReleaseGeometry(geom);
        check_ray_device("rtcSetNewGeometryBuffer");
        throw std::runtime_error("Embree: cannot allocate geometry buffers");
      }
      for (size_t v = 0; v < mesh->vertex_count(); ++v) {
        vb[3 * v + 0] = mesh->positions[v].x;
        vb[3 * v + 1] = mesh->positions[v].y;
        vb[3 * v + 2] = mesh->positions[v].z;
      }
      Triangles tris;
      tris.mesh = uint32_t(m);
      tris.face.resize(triangles);
      tris.corners.resize(3 * triangles);
      tbb::parallel_for(tbb::blocked_range<size_t>(0, mesh->face_count(), 4096),
                        [&](const tbb::blocked_range<size_t>& r) {
                          for (size_t f = r.begin(); f != r.end(); ++f) {
                            const uint32_t begin = mesh->face_begin[f];
                            const uint32_t* cv = mesh->corner_vertex.data() + begin;
                            uint32_t* out = ib + 3 * first[f];
                            uint32_t* corners = tris.corners.data() + 3 * first[f];
                            for (size_t t = first[f]; t < first[f + 1]; ++t)
                              tris.face[t] = uint32_t(f);
                            if (mesh->face_size(f) == 3) {
                              for (uint32_t i = 0; i < 3; ++i) {
                                out[i] = cv[i];
                                corners[i] = begin + i;
                              }
                              continue;
                            }
                            const std::vector<uint32_t> tri = triangulate_face(*mesh, f);
                            for (size_t i = 0; i < tri.size(); ++i) {
                              out[i] = cv[tri[i]];
                              corners[i] = begin + tri[i];
                            }
                          }
                        });
      rtcCommitGeometry(geom);
      const unsigned id = rtcAttachGeometry(scene_, geom);
      rtcReleaseGeometry(geom);
      // IDs are handed out in order from 0 in a fresh scene.
      if (id != geometries_.size()) throw std::runtime_error("Embree: unexpected geometry ID");
      geometries_.push_back(std::move(tris));
      check_ray_device("adding a mesh");
    }
    rtcCommitScene(scene_);
    check_ray_device("rtcCommitScene");
  } catch (...) {
    rtcReleaseScene(scene_);
    throw;
  }
}

RayScene::~RayScene() {
  rtcReleaseScene(scene_);
}

RTCRay occlusion_ray(glm::vec3 origin, glm::vec3 dir, float tnear, float tfar, unsigned id) {
  RTCRay ray;
  ray.org_x = origin.x;
  ray.org_y = origin.y;
  ray.org_z = origin.z;
  ray.dir_x = dir.x;
  ray.dir_y = dir.y;
  ray.dir_z = dir.z;
  ray.tnear = tnear;
  ray.tfar = tfar;
  ray.time = 0.0f;
  ray.mask = 0xFFFFFFFFu;
  ray.id = id;
  ray.flags = 0;
  return ray;
}

bool RayScene::occluded(glm::vec3 origin, glm::vec3 dir, float tnear, float tfar) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay ray = occlusion_ray(origin, dir, tnear, tfar);
  rtcOccluded1(scene_, &ctx, &ray);
  return ray.tfar < 0.0f;
}

void RayScene::occluded(RTCRay* rays, size_t count, bool coherent) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  if (coherent) ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcOccluded1M(scene_, &ctx, rays, unsigned(count), sizeof(RTCRay));
}

RTCRayHit intersection_ray(glm::vec3 origin, glm::vec3 dir, float tnear, float tfar, unsigned id) {
  RTCRayHit rh;
  rh.ray = occlusion_ray(origin, dir, tnear, tfar, id);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  return rh;
}

bool RayScene::intersect(glm::vec3 origin, glm::vec3 dir, float tnear, float tfar,
                         RayHit& hit) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh = intersection_ray(origin, dir, tnear, tfar);
  rtcIntersect1(scene_, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
  hit = hit_of(rh);
  return true;
}

void RayScene::intersect(RTCRayHit* rays, size_t count, bool coherent) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  if (coherent) ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcIntersect1M(scene_, &ctx, rays, unsigned(count), sizeof(RTCRayHit));
}

RayHit RayScene::hit_of(const RTCRayHit& rh) const {
  const Triangles& g = geometries_.at(rh.hit.geomID);
  const uint32_t prim = rh.hit.primID;
  RayHit hit;
  hit.t = rh.ray.tfar;
  hit.mesh = g.mesh;
  hit.face = g.face.at(prim);
  hit.corners = glm::uvec3(g.corners[3 * prim], g.corners[3 * prim + 1], g.corners[3 * prim + 2]);
  // Embree's u weights the second vertex, v the third.
  hit.weights = glm::vec3(1.0f - rh.hit.u - rh.hit.v, rh.hit.u, rh.hit.v);
  return hit;
}

}  // namespace kiln
