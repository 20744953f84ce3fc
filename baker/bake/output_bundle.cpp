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

json bounds_to_json(const PreviewBounds& b) {
  return {b.valid, {b.min.x, b.min.y, b.min.z}, {b.max.x, b.max.y, b.max.z}};
}

PreviewBounds bounds_from_json(const json& j) {
  PreviewBounds b;
  b.valid = j.at(0).get<bool>();
  for (int k = 0; k < 3; ++k) {
    b.min[k] = j.at(1).at(k).get<float>();
    b.max[k] = j.at(2).at(k).get<float>();
  }
  return b;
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
  h.add("kiln outputs 1 " KILN_VERSION);
  h.add(project_name);
  add_preview_options(h, opts);
  h.add(pack_level_name(pack_level));
  for (const ResolvedExport& x : graph.exports) add_export(h, graph, x);
  return h.finish();
}

Hash128 export_entry_key(const Graph& graph, size_t export_index, const BakeOptions& opts) {
  const ResolvedExport& x = graph.exports.at(export_index);
  Hasher h;
  h.add("kiln export 1 " KILN_VERSION);
  add_preview_options(h, opts);
  add_export(h, graph, x);
  // Previews name the op they show.
  h.add(graph.nodes[x.node].id);
  return h.finish();
}

std::vector<uint8_t> encode_export_entry(const ExportEntry& entry) {
  std::vector<std::vector<uint8_t>> chunks;
  for (const GeoBuffer& g : entry.geobuffers) chunks.push_back(encode_geobuffer(g));
  json meta;
  meta["geobuffers"] = json::array();
  size_t rest = 0;
  for (const std::vector<uint8_t>& c : chunks) {
    meta["geobuffers"].push_back(c.size());
    rest += c.size();
  }
  meta["files"] = json::array();
  for (const GltfFile& f : entry.files) {
    meta["files"].push_back({f.name, f.bytes.size()});
    rest += f.bytes.size();
  }
  meta["bounds"] = bounds_to_json(entry.bounds);
  std::vector<uint8_t> out = begin_json_headed(meta, rest);
  for (const std::vector<uint8_t>& c : chunks) out.insert(out.end(), c.begin(), c.end());
  for (const GltfFile& f : entry.files) out.insert(out.end(), f.bytes.begin(), f.bytes.end());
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
    for (const json& f : meta.at("files")) {
      GltfFile file{f.at(0).get<std::string>(), {}};
      if (!is_plain_file_name(file.name))
        throw std::runtime_error("a file name is not a plain name");
      std::span<const uint8_t> part = take(f.at(1).get<uint64_t>());
      file.bytes.assign(part.begin(), part.end());
      e.files.push_back(std::move(file));
    }
    if (at != blobs.size()) throw std::runtime_error("bytes after the last part");
    e.bounds = bounds_from_json(meta.at("bounds"));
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
