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
    for (const Mesh* mesh : meshes) {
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
      tbb::parallel_for(tbb::blocked_range<size_t>(0, mesh->face_count(), 4096),
                        [&](const tbb::blocked_range<size_t>& r) {
                          for (size_t f = r.begin(); f != r.end(); ++f) {
                            const uint32_t* cv = mesh->corner_vertex.data() + mesh->face_begin[f];
                            uint32_t* out = ib + 3 * first[f];
                            if (mesh->face_size(f) == 3) {
                              out[0] = cv[0];
                              out[1] = cv[1];
                              out[2] = cv[2];
                              continue;
                            }
                            const std::vector<uint32_t> tri = triangulate_face(*mesh, f);
                            for (size_t i = 0; i < tri.size(); ++i) out[i] = cv[tri[i]];
                          }
                        });
      rtcCommitGeometry(geom);
      rtcAttachGeometry(scene_, geom);
      rtcReleaseGeometry(geom);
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

}  // namespace kiln
