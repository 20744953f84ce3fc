// check_tangent_frames PATH...: checks the tangent handedness of every .glb,
// .gltf and .kpack file under each PATH (a file or a folder, searched
// recursively) as tests/tools/tangent_frames.h describes, printing one line
// per file that has tangents and a total per PATH.
//
// Exit status 1 when a corner's bitangent or tangent is wrong, a file cannot
// be read, or a PATH yields no checked corner at all: a check that saw no
// tangent proves nothing.

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "tests/tools/tangent_frames.h"

namespace fs = std::filesystem;
using kiln::test::FileReport;
using kiln::test::FrameCounts;

namespace {

bool checkable(const fs::path& p) {
  const std::string ext = p.extension().string();
  return ext == ".glb" || ext == ".gltf" || ext == ".kpack";
}

std::vector<fs::path> files_under(const fs::path& root) {
  std::vector<fs::path> out;
  if (fs::is_regular_file(root)) {
    out.push_back(root);
    return out;
  }
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file() && checkable(e.path())) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s PATH...\n", argv[0]);
    return 2;
  }
  bool failed = false;
  FrameCounts all;
  for (int i = 1; i < argc; ++i) {
    const fs::path root = argv[i];
    if (!fs::exists(root)) {
      std::printf("FAIL %s: does not exist\n", root.c_str());
      failed = true;
      continue;
    }
    FrameCounts total;
    size_t files = 0, files_with_tangents = 0;
    for (const fs::path& p : files_under(root)) {
      ++files;
      const FileReport r = p.extension() == ".kpack" ? kiln::test::check_kpack_file(p)
                                                     : kiln::test::check_gltf_file(p);
      const std::string name =
          fs::is_directory(root) ? p.lexically_relative(root).string() : p.string();
      const FrameCounts& c = r.counts;
      if (!r.error.empty()) failed = true;
      // Files without a single tangent say nothing; they are only counted.
      if (!r.error.empty() || c.checked || c.skipped() || !r.notes.empty()) {
        ++files_with_tangents;
        std::printf("%s\n", kiln::test::describe(r, name).c_str());
      }
      total.add(c);
    }
    FileReport summary;
    summary.counts = total;
    const std::string label = root.string() + " (" + std::to_string(files) + " files, " +
                              std::to_string(files_with_tangents) + " with tangents)";
    std::printf("%s\n\n", kiln::test::describe(summary, label).c_str());
    if (total.checked == 0) {
      std::printf("FAIL %s: no corner with a tangent was checked\n", root.c_str());
      failed = true;
    }
    all.add(total);
  }
  if (all.wrong) {
    std::printf("FAIL: %llu of %llu corners have a bitangent that does not point toward -dP/dv\n",
                (unsigned long long)all.wrong, (unsigned long long)all.checked);
    failed = true;
  }
  if (all.tangent_reversed) {
    std::printf("FAIL: %llu of %llu corners have a tangent that does not point toward +u\n",
                (unsigned long long)all.tangent_reversed, (unsigned long long)all.checked);
    failed = true;
  }
  if (!failed)
    std::printf("OK: %llu corners checked, none wrong\n", (unsigned long long)all.checked);
  return failed ? 1 : 0;
}
