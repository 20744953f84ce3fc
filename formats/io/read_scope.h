// Which files a bake may read. Every path a project names (includes, file
// parameters, glTF buffer and image URIs, OBJ material libraries) is resolved
// through a ReadScope, which follows symbolic links and accepts the result
// only inside the project root or a folder opened explicitly
// (`kiln bake --root DIR --allow-path DIR`).
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace kiln {

// A path a ReadScope refuses; what() says why ("absolute paths are not
// read ...", "resolves outside the project root ..."), without the path
// itself, which the caller quotes along with where it was written.
class PathError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class ReadScope {
 public:
  // A scope that admits nothing.
  ReadScope() = default;
  // Admits files inside `root` and inside each folder of `allowed`, all
  // taken as they are after following links (they need not exist yet).
  explicit ReadScope(const std::filesystem::path& root,
                     const std::vector<std::filesystem::path>& allowed = {});

  // The file that `reference` names when written in a file in folder `base`:
  // the absolute path with every link followed, inside the root or an allowed
  // folder. Throws PathError for an empty reference, a URI (anything with a
  // scheme, such as `file:` or `http:`), an absolute path outside the allowed
  // folders, and a relative one that ends up outside the root (through `..` or
  // a link). Whether the file exists is the caller's question.
  std::filesystem::path resolve(const std::filesystem::path& base,
                                std::string_view reference) const;

  // Whether `path` (absolute, links followed) lies inside the root or an
  // allowed folder.
  bool admits(const std::filesystem::path& path) const;

  const std::filesystem::path& root() const { return root_; }
  const std::vector<std::filesystem::path>& allowed() const { return allowed_; }

 private:
  std::filesystem::path root_;  // empty: nothing is admitted
  std::vector<std::filesystem::path> allowed_;
};

// Whether `reference` starts with a URI scheme ("file:", "http:", "data:").
bool has_uri_scheme(std::string_view reference);

}  // namespace kiln
