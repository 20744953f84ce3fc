// The `--report` document of a run.
#include <nlohmann/json.hpp>

#include "baker/bake/bake.h"

namespace kiln {

namespace {

nlohmann::json file_json(const FileReport& f) {
  return {{"path", f.path.string()}, {"bytes", f.bytes}, {"written", f.written}};
}

nlohmann::json bounds_json(const PreviewBounds& b) {
  return {{"min", {b.min.x, b.min.y, b.min.z}}, {"max", {b.max.x, b.max.y, b.max.z}}};
}

}  // namespace

nlohmann::json report_json(const std::vector<BakeReport>& reports, double total_ms) {
  using nlohmann::json;
  json projects = json::array();
  json all_ops = json::array();
  json all_exports = json::array();
  size_t peak = 0;
  for (const BakeReport& r : reports) {
    json ops = json::array();
    for (const OpReport& o : r.ops) {
      json j{{"id", o.id},
             {"op", o.op},
             {"hash", o.hash},
             {"ms", o.ms},
             {"output_bytes", o.output_bytes},
             {"peak_bytes", o.peak_bytes},
             {"cached", o.cached},
             {"log", json::array()},
             {"project", r.project}};
      for (const OpLogLine& line : o.log) {
        json l{{"message", line.message}};
        if (!line.param.empty()) l["param"] = line.param;
        j["log"].push_back(l);
      }
      ops.push_back(j);
      all_ops.push_back(j);
    }
    json exports = json::array();
    for (const ExportReport& e : r.exports) {
      json files = json::array();
      for (const FileReport& f : e.files) files.push_back(file_json(f));
      json j{{"name", e.name}, {"files", files}, {"project", r.project}};
      if (e.bounds.valid) j["bounds"] = bounds_json(e.bounds);
      exports.push_back(j);
      all_exports.push_back(j);
    }
    peak = std::max(peak, r.peak_bytes);
    json pj{{"name", r.project}, {"file", r.file.string()},    {"ok", r.ok},
            {"ms", r.ms},        {"peak_bytes", r.peak_bytes}, {"threads", r.threads},
            {"ops", ops},        {"exports", exports}};
    pj["interrupted"] = r.cancelled;
    json stages = json::object(), spans = json::object();
    for (const auto& [name, span] : r.stages) {
      stages[name] = span.ms();
      spans[name] = {span.begin, span.end};
    }
    pj["stages"] = stages;
    pj["stage_spans"] = spans;
    pj["preview_meshes_encoded"] = r.preview_meshes_encoded;
    if (r.ok) {
      pj["pack"] = file_json(r.pack);
      pj["pack"]["chunks_encoded"] = r.pack_build.chunks_encoded;
      pj["pack"]["chunks_cached"] = r.pack_build.chunks_cached;
      pj["pack"]["encode_ms"] = r.pack_build.encode_ms;
      pj["pack"]["level"] = pack_level_name(r.pack_build.level);
    }
    if (r.ok && !r.scene.empty()) {
      json files = json::array();
      for (const FileReport& f : r.scene) files.push_back(file_json(f));
      pj["scene"] = {{"path", r.scene.front().path.string()}, {"files", files}};
      if (r.scene_bounds.valid) pj["scene"]["bounds"] = bounds_json(r.scene_bounds);
    }
    projects.push_back(pj);
  }
  return {{"kiln_report", 1},   {"ops", all_ops}, {"exports", all_exports},
          {"peak_bytes", peak}, {"ms", total_ms}, {"projects", projects}};
}

}  // namespace kiln
