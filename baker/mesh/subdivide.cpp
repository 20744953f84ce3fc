#include "baker/mesh/subdivide.h"

#include <algorithm>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>
#include <tbb/parallel_for.h>
#include <tbb/task_group.h>

#include "baker/mesh/adjacency.h"
#include "baker/mesh/huge_pages.h"
#include "baker/mesh/normals.h"

namespace kiln {

namespace Far = OpenSubdiv::Far;
namespace Sdc = OpenSubdiv::Sdc;

namespace {

// What PrimvarRefiner interpolates: any GLM vector, float weights.
template <class T>
struct Primvar {
  T v;
  void Clear() { v = T(0.0f); }
  void AddWithWeight(const Primvar& src, float w) { v += w * src.v; }
};

// A primvar through all levels: level l's values in buffers[l].
template <class T>
using LevelBuffers = std::vector<std::vector<Primvar<T>>>;

// Face-varying value indices for one per-corner attribute: corners on the same
// vertex with equal values share an index, so only real seams stay seams.
template <class T>
struct FVarChannel {
  std::vector<Far::Index> index;  // per corner
  std::vector<Primvar<T>> values;
};

template <class T>
bool value_less(const T& a, const T& b) {
  for (int i = 0; i < T::length(); ++i)
    if (a[i] != b[i]) return a[i] < b[i];
  return false;
}

template <class T>
FVarChannel<T> weld_fvar(const Mesh& mesh, const std::vector<T>& attr) {
  const size_t nc = mesh.corner_count();
  std::vector<uint32_t> order(nc);
  for (size_t c = 0; c < nc; ++c) order[c] = uint32_t(c);
  auto less = [&](uint32_t a, uint32_t b) {
    const uint32_t va = mesh.corner_vertex[a], vb = mesh.corner_vertex[b];
    if (va != vb) return va < vb;
    if (value_less(attr[a], attr[b])) return true;
    if (value_less(attr[b], attr[a])) return false;
    return a < b;
  };
  std::sort(order.begin(), order.end(), less);
  FVarChannel<T> ch;
  ch.index.resize(nc);
  for (size_t i = 0; i < nc; ++i) {
    const uint32_t c = order[i];
    const bool same = i > 0 && mesh.corner_vertex[order[i - 1]] == mesh.corner_vertex[c] &&
                      attr[order[i - 1]] == attr[c];
    if (!same) ch.values.push_back({attr[c]});
    ch.index[c] = Far::Index(ch.values.size() - 1);
  }
  return ch;
}

Sdc::Options sdc_options(const SubdivideOptions& o) {
  Sdc::Options s;
  s.SetVtxBoundaryInterpolation(o.boundary == SubdivBoundary::edges_only
                                    ? Sdc::Options::VTX_BOUNDARY_EDGE_ONLY
                                    : Sdc::Options::VTX_BOUNDARY_EDGE_AND_CORNER);
  static constexpr Sdc::Options::FVarLinearInterpolation kFVar[] = {
      Sdc::Options::FVAR_LINEAR_NONE,          Sdc::Options::FVAR_LINEAR_CORNERS_ONLY,
      Sdc::Options::FVAR_LINEAR_CORNERS_PLUS1, Sdc::Options::FVAR_LINEAR_CORNERS_PLUS2,
      Sdc::Options::FVAR_LINEAR_BOUNDARIES,    Sdc::Options::FVAR_LINEAR_ALL};
  s.SetFVarLinearInterpolation(kFVar[int(o.fvar_linear)]);
  return s;
}

// Creases on edges that exist: OpenSubdiv warns on stdout about the others.
void existing_creases(const Mesh& mesh, std::vector<Far::Index>& pairs,
                      std::vector<float>& weights) {
  if (mesh.creases.empty()) return;
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  edges.reserve(mesh.corner_count());
  for (size_t f = 0; f < mesh.face_count(); ++f) {
    const uint32_t b = mesh.face_begin[f], n = mesh.face_size(f);
    for (uint32_t i = 0; i < n; ++i) {
      const uint32_t u = mesh.corner_vertex[b + i], v = mesh.corner_vertex[b + (i + 1) % n];
      edges.push_back({std::min(u, v), std::max(u, v)});
    }
  }
  std::sort(edges.begin(), edges.end());
  for (const EdgeCrease& e : mesh.creases) {
    if (e.weight <= 0.0f || !std::binary_search(edges.begin(), edges.end(), std::pair{e.a, e.b}))
      continue;
    pairs.push_back(Far::Index(e.a));
    pairs.push_back(Far::Index(e.b));
    weights.push_back(std::min(e.weight, 10.0f));
  }
}

template <class T>
void refine_vertex_primvar(const Far::PrimvarRefiner& pr, int levels, LevelBuffers<T>& buf,
                           const Far::TopologyRefiner& r) {
  for (int l = 1; l <= levels; ++l) {
    resize_huge(buf[l], size_t(r.GetLevel(l).GetNumVertices()));
    auto dst = buf[l].data();
    pr.Interpolate(l, buf[l - 1].data(), dst);
  }
}

template <class T>
void refine_fvar_primvar(const Far::PrimvarRefiner& pr, int levels, LevelBuffers<T>& buf,
                         const Far::TopologyRefiner& r, int channel) {
  for (int l = 1; l <= levels; ++l) {
    resize_huge(buf[l], size_t(r.GetLevel(l).GetNumFVarValues(channel)));
    auto dst = buf[l].data();
    pr.InterpolateFaceVarying(l, buf[l - 1].data(), dst, channel);
  }
}

}  // namespace

size_t subdivided_face_count(const Mesh& mesh, int levels) {
  if (levels <= 0) return mesh.face_count();
  size_t n = mesh.corner_count();
  for (int l = 1; l < levels; ++l) n *= 4;
  return n;
}

Mesh subdivide_catmull_clark(const Mesh& mesh, const SubdivideOptions& options) {
  if (options.levels < 0 || options.levels > kMaxSubdivideLevels)
    throw std::invalid_argument("levels must be in [0, " + std::to_string(kMaxSubdivideLevels) +
                                "]");
  if (const std::string e = mesh_consistency_error(mesh); !e.empty())
    throw std::invalid_argument("inconsistent mesh: " + e);
  const size_t out_faces = subdivided_face_count(mesh, options.levels);
  if (out_faces > kMaxSubdivideFaces)
    throw std::invalid_argument(std::to_string(options.levels) + " levels would make " +
                                std::to_string(out_faces) + " faces, more than the cap of " +
                                std::to_string(kMaxSubdivideFaces));
  if (options.levels == 0 || mesh.face_count() == 0) return mesh;
  const int levels = options.levels;

  // Topology.
  std::vector<int> face_sizes(mesh.face_count());
  for (size_t f = 0; f < mesh.face_count(); ++f) face_sizes[f] = int(mesh.face_size(f));
  std::vector<Far::Index> crease_pairs;
  std::vector<float> crease_weights;
  existing_creases(mesh, crease_pairs, crease_weights);

  const bool has_uv0 = !mesh.corner_uv0.empty(), has_uv1 = !mesh.corner_uv1.empty();
  const bool has_color = !mesh.corner_color.empty();
  FVarChannel<glm::vec2> uv0, uv1;
  FVarChannel<glm::vec4> color;
  {
    tbb::task_group g;
    if (has_uv0) g.run([&] { uv0 = weld_fvar(mesh, mesh.corner_uv0); });
    if (has_uv1) g.run([&] { uv1 = weld_fvar(mesh, mesh.corner_uv1); });
    if (has_color) g.run([&] { color = weld_fvar(mesh, mesh.corner_color); });
    g.wait();
  }
  std::vector<Far::TopologyDescriptor::FVarChannel> channels;
  int ch_uv0 = -1, ch_uv1 = -1, ch_color = -1;
  auto add_channel = [&](auto& ch, int& id) {
    id = int(channels.size());
    Far::TopologyDescriptor::FVarChannel c;
    c.numValues = int(ch.values.size());
    c.valueIndices = ch.index.data();
    channels.push_back(c);
  };
  if (has_uv0) add_channel(uv0, ch_uv0);
  if (has_uv1) add_channel(uv1, ch_uv1);
  if (has_color) add_channel(color, ch_color);

  Far::TopologyDescriptor desc;
  desc.numVertices = int(mesh.vertex_count());
  desc.numFaces = int(mesh.face_count());
  desc.numVertsPerFace = face_sizes.data();
  desc.vertIndicesPerFace = reinterpret_cast<const Far::Index*>(mesh.corner_vertex.data());
  desc.numCreases = int(crease_weights.size());
  desc.creaseVertexIndexPairs = crease_pairs.data();
  desc.creaseWeights = crease_weights.data();
  desc.numFVarChannels = int(channels.size());
  desc.fvarChannels = channels.data();

  using Factory = Far::TopologyRefinerFactory<Far::TopologyDescriptor>;
  std::unique_ptr<Far::TopologyRefiner> refiner(
      Factory::Create(desc, Factory::Options(Sdc::SCHEME_CATMARK, sdc_options(options))));
  if (!refiner) throw std::invalid_argument("OpenSubdiv rejected the mesh topology");
  Far::TopologyRefiner::UniformOptions uniform(levels);
  // Edges of the last level are only needed to carry creases out.
  uniform.fullTopologyInLastLevel = !crease_weights.empty();
  refiner->RefineUniform(uniform);
  const Far::TopologyLevel& last = refiner->GetLevel(levels);

  // Primvars: each channel is independent, so they refine side by side.
  Far::PrimvarRefiner pr(*refiner);
  LevelBuffers<glm::vec3> pos(size_t(levels + 1));
  LevelBuffers<glm::vec2> t0(size_t(levels + 1)), t1(size_t(levels + 1));
  LevelBuffers<glm::vec4> col(size_t(levels + 1));
  pos[0].resize(mesh.vertex_count());
  for (size_t v = 0; v < mesh.vertex_count(); ++v) pos[0][v].v = mesh.positions[v];
  if (has_uv0) t0[0] = std::move(uv0.values);
  if (has_uv1) t1[0] = std::move(uv1.values);
  if (has_color) col[0] = std::move(color.values);

  Mesh out;
  const size_t nf = size_t(last.GetNumFaces());
  const size_t nc = size_t(last.GetNumFaceVertices());
  {
    tbb::task_group g;
    g.run([&] { refine_vertex_primvar(pr, levels, pos, *refiner); });
    if (has_uv0) g.run([&] { refine_fvar_primvar(pr, levels, t0, *refiner, ch_uv0); });
    if (has_uv1) g.run([&] { refine_fvar_primvar(pr, levels, t1, *refiner, ch_uv1); });
    if (has_color) g.run([&] { refine_fvar_primvar(pr, levels, col, *refiner, ch_color); });
    // Per-face data follows the parent face down the levels.
    g.run([&] {
      std::vector<uint32_t> mat = mesh.face_material;
      std::vector<uint8_t> sel = mesh.face_selected;
      for (int l = 1; l <= levels; ++l) {
        const Far::TopologyLevel& lv = refiner->GetLevel(l);
        std::vector<uint32_t> m2(size_t(lv.GetNumFaces()));
        std::vector<uint8_t> s2(sel.empty() ? 0 : m2.size());
        for (size_t f = 0; f < m2.size(); ++f) {
          const Far::Index p = lv.GetFaceParentFace(Far::Index(f));
          m2[f] = mat[size_t(p)];
          if (!sel.empty()) s2[f] = sel[size_t(p)];
        }
        mat = std::move(m2);
        sel = std::move(s2);
      }
      out.face_material = std::move(mat);
      out.face_selected = std::move(sel);
    });
    if (!mesh.vertex_selected.empty())
      g.run([&] {
        std::vector<uint8_t> sel = mesh.vertex_selected;
        for (int l = 0; l < levels; ++l) {
          const Far::TopologyLevel& lv = refiner->GetLevel(l);
          std::vector<uint8_t> s2(size_t(refiner->GetLevel(l + 1).GetNumVertices()), 0);
          for (Far::Index v = 0; v < lv.GetNumVertices(); ++v)
            s2[size_t(lv.GetVertexChildVertex(v))] = sel[size_t(v)];
          for (Far::Index e = 0; e < lv.GetNumEdges(); ++e) {
            const auto ev = lv.GetEdgeVertices(e);
            s2[size_t(lv.GetEdgeChildVertex(e))] = sel[size_t(ev[0])] && sel[size_t(ev[1])];
          }
          for (Far::Index f = 0; f < lv.GetNumFaces(); ++f) {
            bool all = true;
            for (Far::Index v : lv.GetFaceVertices(f)) all = all && sel[size_t(v)];
            s2[size_t(lv.GetFaceChildVertex(f))] = all;
          }
          sel = std::move(s2);
        }
        out.vertex_selected = std::move(sel);
      });
    // Faces of the last level: corners straight from its face-vertex array.
    g.run([&] {
      resize_huge(out.face_begin, nf + 1);
      resize_huge(out.corner_vertex, nc);
      size_t c = 0;
      for (size_t f = 0; f < nf; ++f) {
        out.face_begin[f] = uint32_t(c);
        for (Far::Index v : last.GetFaceVertices(Far::Index(f)))
          out.corner_vertex[c++] = uint32_t(v);
      }
      out.face_begin[nf] = uint32_t(c);
    });
    g.wait();
  }

  resize_huge(out.positions, pos[levels].size());
  for (size_t v = 0; v < out.positions.size(); ++v) out.positions[v] = pos[levels][v].v;
  // Face-varying values back to corners, in the same corner order.
  auto to_corners = [&](auto& dst, const auto& values, int channel) {
    resize_huge(dst, nc);
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, nf, 4096),
        [&](const tbb::blocked_range<size_t>& range) {
          for (size_t f = range.begin(); f != range.end(); ++f) {
            const auto fv = last.GetFaceFVarValues(Far::Index(f), channel);
            const uint32_t b = out.face_begin[f];
            for (int i = 0; i < fv.size(); ++i) dst[b + i] = values[fv[i]].v;
          }
        },
        tbb::static_partitioner());
  };
  if (has_uv0) to_corners(out.corner_uv0, t0[levels], ch_uv0);
  if (has_uv1) to_corners(out.corner_uv1, t1[levels], ch_uv1);
  if (has_color) to_corners(out.corner_color, col[levels], ch_color);

  if (!crease_weights.empty()) {
    for (Far::Index e = 0; e < last.GetNumEdges(); ++e) {
      const float s = last.GetEdgeSharpness(e);
      // Boundary edges are sharp by the boundary rule, not by a crease.
      if (s <= 0.0f || last.GetEdgeFaces(e).size() < 2) continue;
      const auto ev = last.GetEdgeVertices(e);
      const uint32_t a = uint32_t(ev[0]), b = uint32_t(ev[1]);
      out.creases.push_back({std::min(a, b), std::max(a, b), s});
    }
    std::sort(out.creases.begin(), out.creases.end(), [](const EdgeCrease& x, const EdgeCrease& y) {
      return x.a != y.a ? x.a < y.a : x.b < y.b;
    });
  }
  if (!options.normals) return out;
  // The limit surface is smooth except along creases that stay sharp.
  NormalOptions normals;
  normals.smoothing_angle_degrees = 180.0f;
  normals.split_creases = true;
  smooth_corner_normals(out, build_adjacency(out), normals, out.corner_normal);
  return out;
}

}  // namespace kiln
