#include "baker/bake/output_bundle.h"

#include <nlohmann/json.hpp>

#include "baker/cache/json_head.h"
#include "packer/pack_records.h"

#ifndef KILN_VERSION
#define KILN_VERSION "0.0.0"
#endif

namespace kiln {

namespace {

using nlohmann::json;

json vec3_json(const glm::vec3& v) {
  return {v.x, v.y, v.z};
}

glm::vec3 vec3_from(const json& j) {
  return {j.at(0).get<float>(), j.at(1).get<float>(), j.at(2).get<float>()};
}

json bounds_to_json(const PreviewBounds& b) {
  return {b.valid, vec3_json(b.min), vec3_json(b.max)};
}

PreviewBounds bounds_from_json(const json& j) {
  return {j.at(0).get<bool>(), vec3_from(j.at(1)), vec3_from(j.at(2))};
}

// Whether `name` is one plain file name: a damaged entry must not make a bake
// write anywhere but its output directory.
bool is_plain_file_name(const std::string& name) {
  return !name.empty() && name.find('/') == std::string::npos && name != "." && name != "..";
}

void add_preview_options(Hasher& h, const BakeOptions& opts) {
  h.add(uint64_t(opts.gltf_files) | uint64_t(opts.preview.draco) << 1 |
        uint64_t(opts.preview.quantize) << 2);
}

// An export's declaration and the content hashes of what it reads.
void add_export(Hasher& h, const Graph& graph, const ResolvedExport& x) {
  const json decl{x.decl.name,   x.decl.mesh.empty(), x.decl.program, x.decl.materials,
                  x.decl.vertex, x.decl.compression,  x.decl.sprites};
  h.add(decl.dump());
  h.add(graph.nodes[x.node].hash);
  for (size_t m : x.materials) h.add(graph.nodes[m].hash);
}

}  // namespace

Hash128 output_bundle_key(const Graph& graph, const std::string& project_name,
                          const BakeOptions& opts, PackLevel pack_level) {
  Hasher h;
  // The version: a new kiln may pack or preview the same values differently.
  // 2: a mesh export's defaults became every attribute, compact, meshopt_zstd.
  h.add("kiln outputs 2 " KILN_VERSION);
  h.add(project_name);
  add_preview_options(h, opts);
  h.add(pack_level_name(pack_level));
  for (const ResolvedExport& x : graph.exports) add_export(h, graph, x);
  return h.finish();
}

Hash128 export_entry_key(const Graph& graph, size_t export_index, const BakeOptions& opts) {
  const ResolvedExport& x = graph.exports.at(export_index);
  Hasher h;
  // 2: compact defaults (as for the outputs key); 3: the preview mesh
  // encoded; 4: its slots read off the encoded mesh.
  h.add("kiln export 4 " KILN_VERSION);
  add_preview_options(h, opts);
  add_export(h, graph, x);
  // Previews name the op they show.
  h.add(graph.nodes[x.node].id);
  return h.finish();
}

namespace {

json preview_mesh_json(const PreviewMesh& m) {
  const GltfEncodedMesh& e = *m.encoded;
  return {{"primitives", e.primitives},
          {"accessors", e.accessors},
          {"views", e.views},
          {"materials", e.materials},
          {"node_translation", e.node_translation},
          {"node_scale", e.node_scale},
          {"draco", e.draco},
          {"bytes", e.bytes.size()},
          {"min", vec3_json(m.bounds_min)},
          {"max", vec3_json(m.bounds_max)}};
}

// Throws (nlohmann's exceptions) for JSON that is not a preview mesh.
PreviewMesh preview_mesh_from(const json& j, std::span<const uint8_t> bytes) {
  auto e = std::make_shared<GltfEncodedMesh>();
  e->primitives = j.at("primitives");
  e->accessors = j.at("accessors");
  e->views = j.at("views");
  e->materials = j.at("materials").get<std::vector<int>>();
  e->node_translation = j.at("node_translation");
  e->node_scale = j.at("node_scale");
  e->draco = j.at("draco").get<bool>();
  e->bytes.assign(bytes.begin(), bytes.end());
  if (!e->primitives.is_array() || e->materials.size() != e->primitives.size())
    throw std::runtime_error("a preview mesh's primitives do not match its materials");
  PreviewMesh m;
  m.encoded = std::move(e);
  m.bounds_min = vec3_from(j.at("min"));
  m.bounds_max = vec3_from(j.at("max"));
  return m;
}

}  // namespace

std::vector<uint8_t> encode_export_entry(const ExportEntry& entry) {
  std::vector<std::vector<uint8_t>> chunks;
  for (const GeoBuffer& g : entry.geobuffers) chunks.push_back(encode_geobuffer(g));
  json meta;
  meta["geobuffers"] = json::array();
  size_t rest = entry.preview.encoded->bytes.size();
  for (const std::vector<uint8_t>& c : chunks) {
    meta["geobuffers"].push_back(c.size());
    rest += c.size();
  }
  meta["preview"] = preview_mesh_json(entry.preview);
  std::vector<uint8_t> out = begin_json_headed(meta, rest);
  for (const std::vector<uint8_t>& c : chunks) out.insert(out.end(), c.begin(), c.end());
  const std::vector<uint8_t>& bytes = entry.preview.encoded->bytes;
  out.insert(out.end(), bytes.begin(), bytes.end());
  return out;
}

std::optional<ExportEntry> decode_export_entry(std::span<const uint8_t> bytes, std::string& why) {
  std::optional<JsonHeaded> split = split_json_headed(bytes, why);
  if (!split) return std::nullopt;
  const json& meta = split->head;
  const std::span<const uint8_t> blobs = split->rest;
  ExportEntry e;
  try {
    uint64_t at = 0;
    auto take = [&](uint64_t size) {
      if (size > blobs.size() - at) throw std::runtime_error("a part runs past the end");
      std::span<const uint8_t> part = blobs.subspan(at, size);
      at += size;
      return part;
    };
    for (const json& g : meta.at("geobuffers"))
      e.geobuffers.push_back(decode_geobuffer(take(g.get<uint64_t>())));
    const json& preview = meta.at("preview");
    e.preview = preview_mesh_from(preview, take(preview.at("bytes").get<uint64_t>()));
    if (at != blobs.size()) throw std::runtime_error("bytes after the last part");
  } catch (const std::exception& x) {
    why = x.what();
    return std::nullopt;
  }
  return e;
}

std::vector<uint8_t> encode_output_bundle(const OutputBundle& b) {
  json meta;
  meta["files"] = json::array();
  for (const BundleFile& f : b.files) meta["files"].push_back({f.name, f.owner, f.bytes.size()});
  meta["export_bounds"] = json::array();
  for (const PreviewBounds& e : b.export_bounds) meta["export_bounds"].push_back(bounds_to_json(e));
  meta["scene_bounds"] = bounds_to_json(b.scene_bounds);
  meta["warnings"] = json::array();
  for (const BundleWarning& w : b.warnings)
    meta["warnings"].push_back({w.doc, w.pointer, w.op_id, w.message});
  meta["ops"] = json::array();
  for (const OpReport& o : b.ops) {
    json log = json::array();
    for (const OpLogLine& l : o.log) log.push_back({l.param, l.message});
    meta["ops"].push_back({o.id, o.op, o.hash, o.output_bytes, log});
  }
  size_t rest = 0;
  for (const BundleFile& f : b.files) rest += f.bytes.size();
  std::vector<uint8_t> out = begin_json_headed(meta, rest);
  for (const BundleFile& f : b.files) out.insert(out.end(), f.bytes.begin(), f.bytes.end());
  return out;
}

std::optional<OutputBundle> decode_output_bundle(std::span<const uint8_t> bytes, std::string& why) {
  std::optional<JsonHeaded> entry = split_json_headed(bytes, why);
  if (!entry) return std::nullopt;
  const json& meta = entry->head;
  const std::span<const uint8_t> blobs = entry->rest;
  OutputBundle b;
  try {
    uint64_t at = 0;
    for (const json& f : meta.at("files")) {
      const uint64_t size = f.at(2).get<uint64_t>();
      if (size > blobs.size() - at) {
        why = "a file runs past the end";
        return std::nullopt;
      }
      BundleFile file{
          f.at(0).get<std::string>(), f.at(1).get<uint64_t>(),
          std::vector<uint8_t>(blobs.begin() + long(at), blobs.begin() + long(at + size))};
      if (!is_plain_file_name(file.name)) {
        why = "a file name is not a plain name";
        return std::nullopt;
      }
      b.files.push_back(std::move(file));
      at += size;
    }
    if (at != blobs.size()) {
      why = "bytes after the last file";
      return std::nullopt;
    }
    for (const json& e : meta.at("export_bounds")) b.export_bounds.push_back(bounds_from_json(e));
    b.scene_bounds = bounds_from_json(meta.at("scene_bounds"));
    for (const json& w : meta.at("warnings"))
      b.warnings.push_back({w.at(0).get<size_t>(), w.at(1).get<std::string>(),
                            w.at(2).get<std::string>(), w.at(3).get<std::string>()});
    for (const json& o : meta.at("ops")) {
      OpReport r;
      r.id = o.at(0).get<std::string>();
      r.op = o.at(1).get<std::string>();
      r.hash = o.at(2).get<std::string>();
      r.output_bytes = o.at(3).get<size_t>();
      for (const json& l : o.at(4)) r.log.push_back({l.at(0), l.at(1)});
      r.cached = true;
      b.ops.push_back(std::move(r));
    }
  } catch (const std::exception& e) {
    why = e.what();
    return std::nullopt;
  }
  return b;
}

}  // namespace kiln
