// The write stage: every changed output staged beside its place, then all
// renamed into place at once.
#include <fmt/format.h>

#include "baker/bake/bake_run.h"
#include "formats/io/atomic_file.h"

namespace kiln {

namespace fs = std::filesystem;

namespace {

// Temporaries of outputs older than this were left by a bake that was killed
// (a live one renames or removes its own within moments); bakes writing the
// same outputs remove them.
constexpr std::chrono::hours kStaleOutputTemporaryAge{1};

fs::path claim_key(const fs::path& p) {
  return fs::absolute(p).lexically_normal();
}

// Two projects of one run writing the same file would silently lose one.
bool check_claims(BakeRun& run) {
  if (!run.opts.claimed_paths) return true;
  for (const OutputFile& f : run.files)
    if (run.opts.claimed_paths->count(claim_key(f.path)))
      run.diags.error(
          *run.project.docs[0], run.pointer_of(f.owner), "",
          fmt::format("{} is already written by another project of this run", f.path.string()));
  return !run.diags.has_errors();
}

// Every changed file is written to a temporary first, and the renames, which
// are quick, come only when all are: a stop requested until then leaves every
// output as it was (the destructor removes the temporaries).
bool stage_and_commit(BakeRun& run, std::vector<char>& written) {
  StagedFiles staged;
  written.assign(run.files.size(), 0);
  for (size_t i = 0; i < run.files.size(); ++i) {
    try {
      // An output that already holds these bytes keeps its modification
      // time, so tools downstream of a bake see nothing changed.
      written[i] = staged.stage_if_changed(run.files[i].path, run.files[i].bytes);
    } catch (const std::exception& e) {
      run.diags.file_error(run.files[i].path.string(), e.what());
      return false;
    }
  }
  if (run.stop_requested()) return false;
  try {
    staged.commit();
  } catch (const std::exception& e) {
    run.diags.file_error(run.opts.out_dir.string(), e.what());
    return false;
  }
  return true;
}

// What was written, into the report.
void report_files(BakeRun& run, const std::vector<char>& written) {
  BakeReport& report = run.report;
  report.exports.resize(run.graph.exports.size());
  for (size_t i = 0; i < run.graph.exports.size(); ++i) {
    report.exports[i].name = run.graph.exports[i].decl.name;
    report.exports[i].bounds = run.export_bounds[i];
  }
  report.scene_bounds = run.scene_bounds;
  for (size_t i = 0; i < run.files.size(); ++i) {
    const OutputFile& f = run.files[i];
    if (run.opts.claimed_paths) run.opts.claimed_paths->insert(claim_key(f.path));
    FileReport fr{f.path, f.bytes.size(), written[i] != 0};
    if (f.owner == kPackFile)
      report.pack = fr;
    else if (f.owner == kSceneFile)
      report.scene.push_back(fr);
    else
      report.exports[f.owner].files.push_back(fr);
  }
}

}  // namespace

bool write_outputs(BakeRun& run) {
  const double begin = run.now_ms();
  if (!check_claims(run)) return false;
  std::vector<char> written;
  if (!stage_and_commit(run, written)) return false;
  std::vector<fs::path> paths;
  for (const OutputFile& f : run.files) paths.push_back(f.path);
  remove_stale_temporaries(paths, kStaleOutputTemporaryAge);
  report_files(run, written);
  run.time_stage("write", begin, run.now_ms());
  return true;
}

}  // namespace kiln
