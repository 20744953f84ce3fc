#include "baker/bake/bake.h"

#include <chrono>
#include <map>

#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "baker/bake/export_options.h"
#include "baker/bake/preview.h"
#include "baker/graph/evaluator.h"
#include "formats/gltf/gltf_writer.h"
#include "formats/image/png.h"
#include "formats/io/atomic_file.h"
#include "formats/pack/pack_writer.h"
#include "packer/pack_builder.h"
#include "packer/program_static.h"
#include "packer/programs.h"

namespace kiln {

namespace fs = std::filesystem;

namespace {

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

struct OutputFile {
  fs::path path;
  std::vector<uint8_t> bytes;
  size_t export_index = SIZE_MAX;  // SIZE_MAX: the pack
};

// Everything one export turns into, computed before anything is written.
struct ExportOutput {
  PackMeshExport mesh;
  PackTextureExport texture;
  bool is_mesh = false;
  std::vector<uint8_t> file_bytes;  // .glb or .png
};

}  // namespace

bool check_project(const fs::path& path, Diagnostics& diags, Graph* graph) {
  Project project = load_project(path, diags);
  if (diags.has_errors()) return false;
  Graph g = build_graph(project, Registry::global(), diags);
  if (diags.has_errors()) return false;
  for (const ResolvedExport& x : g.exports) {
    ExportOptions unused;
    if (!x.decl.mesh.empty()) read_export_options(x.decl, *project.docs[x.decl.doc], diags, unused);
  }
  if (diags.has_errors()) return false;
  if (graph) *graph = std::move(g);
  return true;
}

BakeReport bake_project(const fs::path& path, const BakeOptions& opts, Diagnostics& diags) {
  auto t0 = std::chrono::steady_clock::now();
  BakeReport report;
  report.file = path;
  Project project = load_project(path, diags);
  report.project = project.name;
  if (diags.has_errors()) return report;
  Graph graph = build_graph(project, Registry::global(), diags);
  if (diags.has_errors()) return report;
  // Export settings are checked before anything runs.
  std::vector<ExportOptions> export_options(graph.exports.size());
  for (size_t i = 0; i < graph.exports.size(); ++i) {
    const ExportDecl& x = graph.exports[i].decl;
    if (!x.mesh.empty()) read_export_options(x, *project.docs[x.doc], diags, export_options[i]);
  }
  if (diags.has_errors()) return report;

  // Roots: every export's mesh or texture and every material it names.
  std::vector<size_t> roots;
  std::map<size_t, size_t> root_index;  // node -> index into roots
  auto want = [&](size_t node) {
    if (root_index.emplace(node, roots.size()).second) roots.push_back(node);
  };
  for (const ResolvedExport& x : graph.exports) {
    want(x.node);
    for (size_t m : x.materials) want(m);
  }

  EvalOptions eo;
  eo.threads = opts.threads;
  if (opts.on_progress) {
    eo.on_op_start = [&](size_t n, size_t done, size_t total) {
      BakeProgress p;
      p.done = done;
      p.total = total;
      p.op_id = graph.nodes[n].id;
      p.op_name = graph.nodes[n].spec->name;
      opts.on_progress(p);
    };
    eo.on_op_done = [&](const OpRunStats& st, size_t done, size_t total) {
      BakeProgress p{done,  total, graph.nodes[st.node].id, graph.nodes[st.node].spec->name,
                     st.ms, true};
      opts.on_progress(p);
    };
  }
  EvalResult result = evaluate(graph, roots, eo);
  for (const OpRunStats& st : result.stats) {
    const GraphNode& n = graph.nodes[st.node];
    report.ops.push_back({n.id, n.spec->name, n.hash.hex(), st.ms, st.output_bytes, st.live_bytes});
  }
  report.peak_bytes = result.peak_bytes;
  for (const EvalError& e : result.errors) {
    const GraphNode& n = graph.nodes[e.node];
    std::string ptr =
        e.param.empty() ? n.pointer : json_pointer_append(n.pointer + "/params", e.param);
    diags.error(*project.docs[n.doc], ptr, n.id,
                fmt::format("{} failed: {}", n.spec->name, e.message));
  }
  if (!result.errors.empty()) return report;

  auto value_of = [&](size_t node) -> const Value& { return result.roots[root_index.at(node)]; };

  // Export processing is independent per export; each writes only its own
  // slot, so the outputs do not depend on the thread count.
  std::vector<ExportOutput> outputs(graph.exports.size());
  std::vector<std::string> errors(graph.exports.size());
  int threads = opts.threads > 0 ? opts.threads : tbb::this_task_arena::max_concurrency();
  tbb::task_arena arena(threads);
  arena.execute([&] {
    tbb::parallel_for(size_t(0), graph.exports.size(), [&](size_t i) {
      const ResolvedExport& x = graph.exports[i];
      ExportOutput& out = outputs[i];
      try {
        if (!x.decl.mesh.empty()) {
          out.is_mesh = true;
          const Mesh& mesh = *std::get<std::shared_ptr<Mesh>>(value_of(x.node));
          out.mesh.name = x.decl.name;
          const ExportOptions& options = export_options[i];
          out.mesh.program = x.decl.program;
          out.mesh.compression = options.compression;
          out.mesh.geobuffers = build_program(mesh, options.program);
          for (size_t m : x.materials)
            out.mesh.materials.push_back(std::get<std::shared_ptr<Material>>(value_of(m)).get());
          // The preview shows the mesh's surface in float32 whatever the
          // program and storage, as the pack's default static GeoBuffers.
          const bool float_static = x.decl.program == "static" && x.decl.vertex.is_null();
          out.file_bytes = build_glb(
              preview_scene(x.decl.name, float_static ? out.mesh.geobuffers : build_static(mesh),
                            out.mesh.materials));
        } else {
          const Texture& tex = *std::get<std::shared_ptr<Texture>>(value_of(x.node));
          out.texture = {x.decl.name, &tex, graph.nodes[x.node].hash};
          out.file_bytes = encode_png_rgba8(tex.rgba.data(), tex.width, tex.height);
        }
      } catch (const std::exception& e) {
        errors[i] = e.what();
      }
    });
  });

  for (size_t i = 0; i < graph.exports.size(); ++i) {
    const ResolvedExport& x = graph.exports[i];
    const JsonDocument& doc = *project.docs[x.decl.doc];
    if (!errors[i].empty()) {
      diags.error(doc, x.decl.pointer, "", fmt::format("export '{}': {}", x.decl.name, errors[i]));
      continue;
    }
    if (outputs[i].is_mesh) {
      uint32_t slots = 0;
      for (const GeoBuffer& gb : outputs[i].mesh.geobuffers)
        slots = std::max(slots, gb.material + 1);
      // Shadow volumes are not shaded: no material is needed.
      if (slots > x.materials.size() && x.decl.program != "shadow")
        diags.warning(
            doc, x.decl.pointer, "",
            fmt::format("export '{}': the mesh uses {} material slot{} but the export names "
                        "{} material{}; the others get the default material",
                        x.decl.name, slots, slots == 1 ? "" : "s", x.materials.size(),
                        x.materials.size() == 1 ? "" : "s"));
    }
  }
  if (diags.has_errors()) return report;

  std::vector<PackMeshExport> meshes;
  std::vector<PackTextureExport> textures;
  std::vector<OutputFile> files;
  for (size_t i = 0; i < outputs.size(); ++i) {
    ExportOutput& out = outputs[i];
    const std::string& name = graph.exports[i].decl.name;
    files.push_back(
        {opts.out_dir / (name + (out.is_mesh ? ".glb" : ".png")), std::move(out.file_bytes), i});
    if (out.is_mesh)
      meshes.push_back(std::move(out.mesh));
    else
      textures.push_back(out.texture);
  }
  files.push_back({opts.out_dir / (project.name + ".kpack"),
                   build_pack(assemble_pack(project.name, meshes, textures)), SIZE_MAX});

  // Two projects of one run writing the same file would silently lose one.
  const JsonDocument& root_doc = *project.docs[0];
  for (const OutputFile& f : files) {
    fs::path key = fs::absolute(f.path).lexically_normal();
    if (opts.claimed_paths && opts.claimed_paths->count(key)) {
      std::string ptr =
          f.export_index == SIZE_MAX ? "/name" : graph.exports[f.export_index].decl.pointer;
      diags.error(
          root_doc, ptr, "",
          fmt::format("{} is already written by another project of this run", f.path.string()));
    }
  }
  if (diags.has_errors()) return report;

  report.exports.resize(graph.exports.size());
  for (size_t i = 0; i < graph.exports.size(); ++i)
    report.exports[i].name = graph.exports[i].decl.name;
  for (const OutputFile& f : files) {
    try {
      write_file_atomic(f.path, f.bytes);
    } catch (const std::exception& e) {
      diags.file_error(f.path.string(), e.what());
      return report;
    }
    if (opts.claimed_paths) opts.claimed_paths->insert(fs::absolute(f.path).lexically_normal());
    FileReport fr{f.path, f.bytes.size()};
    if (f.export_index == SIZE_MAX)
      report.pack = fr;
    else
      report.exports[f.export_index].files.push_back(fr);
  }
  report.ok = true;
  report.ms = ms_since(t0);
  return report;
}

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
             {"project", r.project}};
      ops.push_back(j);
      all_ops.push_back(j);
    }
    json exports = json::array();
    for (const ExportReport& e : r.exports) {
      json files = json::array();
      for (const FileReport& f : e.files)
        files.push_back({{"path", f.path.string()}, {"bytes", f.bytes}});
      json j{{"name", e.name}, {"files", files}, {"project", r.project}};
      exports.push_back(j);
      all_exports.push_back(j);
    }
    peak = std::max(peak, r.peak_bytes);
    json pj{{"name", r.project}, {"file", r.file.string()},    {"ok", r.ok},
            {"ms", r.ms},        {"peak_bytes", r.peak_bytes}, {"ops", ops},
            {"exports", exports}};
    if (r.ok) pj["pack"] = {{"path", r.pack.path.string()}, {"bytes", r.pack.bytes}};
    projects.push_back(pj);
  }
  return {{"kiln_report", 1},   {"ops", all_ops}, {"exports", all_exports},
          {"peak_bytes", peak}, {"ms", total_ms}, {"projects", projects}};
}

}  // namespace kiln
