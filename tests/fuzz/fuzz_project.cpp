// Feeds arbitrary bytes to the project reader and graph checks. Every input
// must end in a clean result or clean diagnostics: no crash, no hang, no
// sanitizer report, and every error must carry a position inside the text.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "baker/graph/graph.h"
#include "formats/project/project_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string_view text(reinterpret_cast<const char*>(data), size);
  kiln::Diagnostics diags;
  // A name in a directory that does not exist, so includes and file
  // parameters in fuzzed input cannot reach real files.
  kiln::Project project =
      kiln::load_project_text(text, "/nonexistent-kiln-fuzz/p.kiln.json", diags);
  if (!diags.has_errors()) kiln::build_graph(project, kiln::Registry::global(), diags);
  for (const kiln::Diagnostic& d : diags.all()) {
    std::string line = d.format();
    if (d.pos.line < 1 || d.pos.col < 1 || line.empty() || d.message.empty()) {
      std::fprintf(stderr, "bad diagnostic: %s\n", line.c_str());
      std::abort();
    }
  }
  return 0;
}
