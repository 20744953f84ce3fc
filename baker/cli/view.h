// `kiln view`: serves a folder of glTF previews to a browser on this machine.
#pragma once

#include <string>

namespace kiln {

struct ViewArgs {
  std::string dir;
  int port = 8080;  // 0: any free port
  std::string viewer_dir;
};

// Serves DIR's previews and the viewer page on 127.0.0.1 until SIGINT or
// SIGTERM. Prints the URL on stdout once listening. Returns the process exit
// code: 0 after a signal, 1 (with the problem on stderr) when DIR, the viewer
// or the port cannot be used.
int run_view(const ViewArgs& args);

}  // namespace kiln
