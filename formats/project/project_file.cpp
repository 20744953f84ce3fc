#include "formats/project/project_file.h"

#include <algorithm>
#include <cctype>
#include <set>
#include <unordered_map>

#include <fmt/format.h>

#include "formats/io/atomic_file.h"
#include "formats/pack/pack_level.h"

namespace kiln {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// CON, PRN, AUX, NUL, COM1-9 and LPT1-9 name devices on Windows whatever
// their extension ("nul.glb" too), so outputs never take them: packs and
// previews get copied to Windows machines.
bool is_windows_device_name(std::string_view name) {
  std::string stem(name.substr(0, name.find('.')));
  for (char& c : stem) c = char(std::toupper(static_cast<unsigned char>(c)));
  if (stem == "CON" || stem == "PRN" || stem == "AUX" || stem == "NUL") return true;
  return stem.size() == 4 && (stem.starts_with("COM") || stem.starts_with("LPT")) &&
         stem[3] >= '1' && stem[3] <= '9';
}

}  // namespace

bool is_valid_output_name(std::string_view name) {
  if (name.empty() || name.size() > kMaxOutputName) return false;
  // No hidden files, no "." or "..", and no trailing dot (which Windows drops).
  if (name.front() == '.' || name.back() == '.') return false;
  for (char c : name) {
    bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
              c == '_' || c == '-' || c == '.';
    if (!ok) return false;
  }
  return !is_windows_device_name(name);
}

bool is_valid_op_id(std::string_view id) {
  if (id.empty() || id.size() > 128) return false;
  char f = id[0];
  if (!((f >= 'a' && f <= 'z') || (f >= 'A' && f <= 'Z') || f == '_')) return false;
  for (char c : id) {
    bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
              c == '_' || c == '-' || c == '.';
    if (!ok) return false;
  }
  return true;
}

namespace {

const char* json_kind(const json& v) {
  switch (v.type()) {
    case json::value_t::null:
      return "null";
    case json::value_t::object:
      return "an object";
    case json::value_t::array:
      return "an array";
    case json::value_t::string:
      return "a string";
    case json::value_t::boolean:
      return "a boolean";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
      return "an integer";
    case json::value_t::number_float:
      return "a number";
    default:
      return "a value";
  }
}

std::string short_json(const json& v) {
  std::string s = v.dump();
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

std::string found_text(const json& v) {
  if (v.is_object() || v.is_array()) return std::string("found ") + json_kind(v);
  return std::string("found ") + json_kind(v) + " " + short_json(v);
}

std::string output_name_error(const std::string& name) {
  return fmt::format(
      "expected 1 to {} letters, digits, '_', '-' or '.', not starting or ending with '.' and "
      "not a reserved device name such as CON or NUL (it becomes a file name), found \"{}\"",
      kMaxOutputName, name);
}

class Loader {
 public:
  Loader(Project& project, Diagnostics& diags, const LoadOptions& options)
      : p_(project), d_(diags), limits_(options.limits), options_(options) {
    p_.limits = options.limits;
  }

  void load_root_text(std::string_view text, const std::string& file) {
    p_.file = file;
    const fs::path abs = start_scope(file);
    p_.sources.push_back(abs);
    if (!root_in_scope(abs, file)) return;
    add_doc(text, file, abs, /*root=*/true);
  }

  void load_root_file(const fs::path& path) {
    p_.file = path;
    const fs::path abs = start_scope(path);
    p_.sources.push_back(abs);
    if (!root_in_scope(abs, path.string())) return;
    std::string text;
    if (!read_text(path, path.string(), text)) return;
    add_doc(text, path.string(), abs, true);
  }

 private:
  Project& p_;
  Diagnostics& d_;
  const Limits& limits_;
  const LoadOptions& options_;
  std::set<fs::path> seen_;      // every file loaded (diamond includes load once)
  std::vector<fs::path> stack_;  // the include chain being loaded (for cycles)
  std::unordered_map<std::string, std::pair<size_t, std::string>> id_where_;

  // Sets up the project's scope (the root defaults to the top file's folder)
  // and returns the top file's absolute path with links followed.
  fs::path start_scope(const fs::path& top) {
    std::error_code ec;
    fs::path abs = fs::weakly_canonical(fs::absolute(top, ec), ec);
    if (ec) abs = fs::absolute(top, ec).lexically_normal();
    p_.scope =
        ReadScope(options_.root.empty() ? abs.parent_path() : options_.root, options_.allowed);
    return abs;
  }

  bool root_in_scope(const fs::path& abs, const std::string& shown) {
    if (p_.scope.admits(abs)) return true;
    d_.file_error(shown, fmt::format("the project file lies outside the project root \"{}\" "
                                     "(--root)",
                                     p_.scope.root().string()));
    return false;
  }

  bool read_text(const fs::path& path, const std::string& shown, std::string& text) {
    try {
      std::vector<uint8_t> bytes = read_file_bytes(path, JsonLimits{}.max_bytes);
      text.assign(bytes.begin(), bytes.end());
      return true;
    } catch (const std::exception&) {
      std::error_code ec;
      if (!fs::exists(path, ec))
        d_.file_error(shown, "no such file");
      else if (fs::is_directory(path, ec))
        d_.file_error(shown, "is a directory, not a project file");
      else
        d_.file_error(shown,
                      fmt::format("cannot read the file (larger than {} bytes, or unreadable)",
                                  JsonLimits{}.max_bytes));
      return false;
    }
  }

  void add_doc(std::string_view text, const std::string& shown, const fs::path& abs, bool root) {
    if (p_.docs.size() >= kMaxProjectFiles) {
      d_.file_error(shown, fmt::format("more than {} project files included", kMaxProjectFiles));
      return;
    }
    seen_.insert(abs);
    auto doc = std::make_unique<JsonDocument>();
    doc->file = shown;
    if (auto err = parse_json(text, *doc)) {
      d_.add({Severity::Error, shown, err->pos, "", "", err->message, ""});
      return;
    }
    size_t index = p_.docs.size();
    p_.docs.push_back(std::move(doc));
    p_.doc_dirs.push_back(abs.parent_path());
    stack_.push_back(abs);
    read_project(index, root);
    stack_.pop_back();
  }

  const JsonDocument& doc(size_t i) const { return *p_.docs[i]; }

  // Reports members of `obj` (at `ptr`) that are not in `allowed`.
  void check_keys(size_t di, const json& obj, const std::string& ptr, const std::string& op_id,
                  const std::vector<std::string>& allowed, const char* what) {
    for (auto it = obj.begin(); it != obj.end(); ++it) {
      if (std::find(allowed.begin(), allowed.end(), it.key()) != allowed.end()) continue;
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "'" : ", '") + a + "'";
      d_.key_error(doc(di), json_pointer_append(ptr, it.key()), op_id,
                   fmt::format("unknown key '{}' in {} (expected one of {})", it.key(), what, list),
                   did_you_mean(it.key(), allowed));
    }
  }

  bool expect_string(size_t di, const json& v, const std::string& ptr, const std::string& op_id,
                     const char* what) {
    if (v.is_string()) return true;
    d_.error(doc(di), ptr, op_id, fmt::format("expected {} (a string), {}", what, found_text(v)));
    return false;
  }

  void read_project(size_t di, bool root) {
    const json& top = doc(di).value;
    if (!top.is_object()) {
      d_.error(doc(di), "", "", "expected a project object {\"kiln\": 1, ...}, " + found_text(top));
      return;
    }
    check_keys(di, top, "", "", {"kiln", "name", "include", "ops", "exports", "pack"},
               "a project file");

    if (!top.contains("kiln")) {
      d_.error(doc(di), "", "", "missing \"kiln\": 1 (the project format version)");
    } else if (!top["kiln"].is_number_integer() ||
               top["kiln"].get<int64_t>() != kProjectFormatVersion) {
      d_.error(doc(di), "/kiln", "",
               fmt::format("expected format version {}, {}", kProjectFormatVersion,
                           found_text(top["kiln"])));
    }

    if (!top.contains("name")) {
      d_.error(doc(di), "", "",
               "missing \"name\" (the project name, used for the pack's file name)");
    } else if (expect_string(di, top["name"], "/name", "", "the project name")) {
      std::string name = top["name"].get<std::string>();
      if (!is_valid_output_name(name))
        d_.error(doc(di), "/name", "", output_name_error(name));
      else if (root)
        p_.name = name;
    }

    // A file's own ops come before those it includes, so a duplicate id is
    // reported in the included file, naming the definition that wins.
    if (top.contains("ops")) read_ops(di, top["ops"]);
    if (top.contains("include")) read_includes(di, top["include"]);
    if (top.contains("pack")) read_pack(di, top["pack"], root);
    if (top.contains("exports")) {
      if (root)
        read_exports(di, top["exports"]);
      else if (!top["exports"].is_array())
        d_.error(doc(di), "/exports", "",
                 "expected an array of exports, " + found_text(top["exports"]));
    }
  }

  // "pack": {"level": ...}, the root file's pack settings.
  void read_pack(size_t di, const json& pack, bool root) {
    if (!root) {
      d_.error(doc(di), "/pack", "",
               "\"pack\" applies to the project file being baked, not to an included file");
      return;
    }
    if (!pack.is_object()) {
      d_.error(doc(di), "/pack", "", "expected a pack settings object, " + found_text(pack));
      return;
    }
    check_keys(di, pack, "/pack", "", {"level"}, "the pack settings");
    if (!pack.contains("level") ||
        !expect_string(di, pack["level"], "/pack/level", "", "a pack level"))
      return;
    const std::string name = pack["level"].get<std::string>();
    std::vector<std::string> names(kPackLevelNames.begin(), kPackLevelNames.end());
    if (std::optional<PackLevel> level = parse_pack_level(name)) {
      p_.pack_level = level;
    } else {
      std::string list;
      for (const std::string& n : names) list += (list.empty() ? "'" : ", '") + n + "'";
      d_.error(doc(di), "/pack/level", "",
               fmt::format("unknown pack level '{}' (expected one of {})", name, list),
               did_you_mean(name, names));
    }
  }

  void read_includes(size_t di, const json& inc) {
    if (!inc.is_array()) {
      d_.error(doc(di), "/include", "", "expected an array of file paths, " + found_text(inc));
      return;
    }
    for (size_t i = 0; i < inc.size(); ++i) {
      std::string ptr = json_pointer_append("/include", i);
      if (!expect_string(di, inc[i], ptr, "", "an include path")) continue;
      std::string rel = inc[i].get<std::string>();
      if (rel.empty()) {
        d_.error(doc(di), ptr, "", "expected an include path, found an empty string");
        continue;
      }
      fs::path target;
      try {
        target = p_.scope.resolve(p_.doc_dirs[di], rel);
      } catch (const PathError& e) {
        d_.error(doc(di), ptr, "", fmt::format("cannot include \"{}\": {}", rel, e.what()));
        continue;
      }
      auto in_stack = std::find(stack_.begin(), stack_.end(), target);
      if (in_stack != stack_.end()) {
        std::string chain;
        for (auto it = in_stack; it != stack_.end(); ++it)
          chain += it->filename().string() + " -> ";
        chain += target.filename().string();
        d_.error(doc(di), ptr, "", "include cycle: " + chain);
        continue;
      }
      if (seen_.count(target)) continue;  // already merged through another include
      // The root is depth 0, so the include read here is at depth stack_.size().
      if (stack_.size() > limits_.max_include_depth) {
        d_.error(doc(di), ptr, "",
                 fmt::format("includes nested deeper than {} (--max-include-depth)",
                             limits_.max_include_depth));
        continue;
      }
      std::string shown = (fs::path(doc(di).file).parent_path() / rel).lexically_normal().string();
      std::string text;
      std::error_code ec;
      p_.sources.push_back(target);
      if (!fs::is_regular_file(target, ec)) {
        d_.error(doc(di), ptr, "",
                 fmt::format("cannot include \"{}\": {}", rel,
                             fs::exists(target, ec) ? "not a regular file" : "no such file"));
        continue;
      }
      if (!read_text(target, shown, text)) continue;
      add_doc(text, shown, target, false);
    }
  }

  void read_ops(size_t di, const json& ops) {
    if (!ops.is_array()) {
      d_.error(doc(di), "/ops", "", "expected an array of ops, " + found_text(ops));
      return;
    }
    for (size_t i = 0; i < ops.size(); ++i) {
      if (p_.ops.size() >= limits_.max_ops) {
        d_.error(doc(di), json_pointer_append("/ops", i), "",
                 fmt::format("more than {} ops in one project (--max-ops)", limits_.max_ops));
        return;
      }
      read_op(di, ops[i], json_pointer_append("/ops", i));
    }
  }

  void read_op(size_t di, const json& o, const std::string& ptr) {
    if (!o.is_object()) {
      d_.error(doc(di), ptr, "", "expected an op object {\"id\", \"op\", ...}, " + found_text(o));
      return;
    }
    OpDecl op;
    op.doc = di;
    op.pointer = ptr;
    bool ok = true;
    if (!o.contains("id")) {
      d_.error(doc(di), ptr, "", "missing \"id\" (a unique name for this op)");
      ok = false;
    } else if (expect_string(di, o["id"], ptr + "/id", "", "an op id")) {
      op.id = o["id"].get<std::string>();
      if (!is_valid_op_id(op.id)) {
        d_.error(
            doc(di), ptr + "/id", "",
            fmt::format("expected an id that starts with a letter or '_' and has only letters, "
                        "digits, '_', '-' or '.', found \"{}\"",
                        op.id));
        ok = false;
      }
    } else {
      ok = false;
    }
    check_keys(di, o, ptr, op.id, {"id", "op", "in", "params"}, "an op");
    if (!o.contains("op")) {
      d_.error(doc(di), ptr, op.id, "missing \"op\" (the operator name, see `kiln ops`)");
      ok = false;
    } else if (expect_string(di, o["op"], ptr + "/op", op.id, "an operator name")) {
      op.op = o["op"].get<std::string>();
    } else {
      ok = false;
    }
    if (o.contains("in")) read_inputs(di, o["in"], ptr + "/in", op);
    if (o.contains("params")) {
      if (o["params"].is_object())
        op.params = o["params"];
      else
        d_.error(doc(di), ptr + "/params", op.id,
                 "expected an object of parameters, " + found_text(o["params"]));
    }
    if (!ok) return;
    auto [it, inserted] = id_where_.try_emplace(op.id, di, ptr);
    if (!inserted) {
      const auto& [first_doc, first_ptr] = it->second;
      SourcePos fp = doc(first_doc).at(first_ptr);
      d_.error(doc(di), ptr + "/id", op.id,
               fmt::format("duplicate op id '{}' (first defined at {}:{}:{})", op.id,
                           doc(first_doc).file, fp.line, fp.col));
      return;
    }
    p_.ops.push_back(std::move(op));
  }

  void read_inputs(size_t di, const json& in, const std::string& ptr, OpDecl& op) {
    if (in.is_array()) {
      for (size_t i = 0; i < in.size(); ++i) {
        std::string ip = json_pointer_append(ptr, i);
        if (expect_string(di, in[i], ip, op.id, "an input op id"))
          op.inputs.push_back({"", in[i].get<std::string>(), ip});
      }
      return;
    }
    if (in.is_object()) {
      op.named_inputs = true;
      for (auto it = in.begin(); it != in.end(); ++it) {
        std::string ip = json_pointer_append(ptr, it.key());
        const json& v = it.value();
        if (v.is_string()) {
          op.inputs.push_back({it.key(), v.get<std::string>(), ip});
        } else if (v.is_array()) {  // several links into one variadic input
          for (size_t i = 0; i < v.size(); ++i) {
            std::string vp = json_pointer_append(ip, i);
            if (expect_string(di, v[i], vp, op.id, "an input op id"))
              op.inputs.push_back({it.key(), v[i].get<std::string>(), vp});
          }
        } else {
          d_.error(doc(di), ip, op.id,
                   "expected an op id (a string) or an array of op ids, " + found_text(v));
        }
      }
      return;
    }
    d_.error(doc(di), ptr, op.id,
             "expected an array of op ids or an object of named inputs, " + found_text(in));
  }

  void read_exports(size_t di, const json& ex) {
    if (!ex.is_array()) {
      d_.error(doc(di), "/exports", "", "expected an array of exports, " + found_text(ex));
      return;
    }
    std::unordered_map<std::string, std::string> names;
    for (size_t i = 0; i < ex.size(); ++i) {
      std::string ptr = json_pointer_append("/exports", i);
      const json& e = ex[i];
      if (!e.is_object()) {
        d_.error(doc(di), ptr, "", "expected an export object {\"name\", ...}, " + found_text(e));
        continue;
      }
      check_keys(
          di, e, ptr, "",
          {"name", "mesh", "texture", "materials", "program", "vertex", "compression", "sprites"},
          "an export");
      ExportDecl x;
      x.doc = di;
      x.pointer = ptr;
      bool ok = true;
      if (!e.contains("name")) {
        d_.error(doc(di), ptr, "", "missing \"name\" (the export's file name)");
        ok = false;
      } else if (expect_string(di, e["name"], ptr + "/name", "", "an export name")) {
        x.name = e["name"].get<std::string>();
        if (!is_valid_output_name(x.name)) {
          d_.error(doc(di), ptr + "/name", "", output_name_error(x.name));
          ok = false;
        } else if (!names.emplace(x.name, ptr).second) {
          d_.error(doc(di), ptr + "/name", "", fmt::format("duplicate export name '{}'", x.name));
          ok = false;
        }
      } else {
        ok = false;
      }
      bool has_mesh = e.contains("mesh"), has_tex = e.contains("texture");
      if (has_mesh == has_tex) {
        d_.error(doc(di), ptr, "",
                 has_mesh ? "an export names either \"mesh\" or \"texture\", not both"
                          : "missing \"mesh\" or \"texture\" (the op id to export)");
        ok = false;
      }
      if (has_mesh && expect_string(di, e["mesh"], ptr + "/mesh", "", "a mesh op id"))
        x.mesh = e["mesh"].get<std::string>();
      if (has_tex && expect_string(di, e["texture"], ptr + "/texture", "", "a texture op id"))
        x.texture = e["texture"].get<std::string>();
      if (e.contains("materials")) {
        const json& m = e["materials"];
        if (has_tex)
          d_.error(doc(di), ptr + "/materials", "", "\"materials\" applies to mesh exports only");
        else if (!m.is_array())
          d_.error(doc(di), ptr + "/materials", "",
                   "expected an array of material op ids, " + found_text(m));
        else
          for (size_t k = 0; k < m.size(); ++k)
            if (expect_string(di, m[k], json_pointer_append(ptr + "/materials", k), "",
                              "a material op id"))
              x.materials.push_back(m[k].get<std::string>());
      }
      if (e.contains("program")) {
        if (has_tex)
          d_.error(doc(di), ptr + "/program", "", "\"program\" applies to mesh exports only");
        else if (expect_string(di, e["program"], ptr + "/program", "", "a program name"))
          x.program = e["program"].get<std::string>();
      }
      for (auto [key, field] :
           {std::pair{"vertex", &x.vertex}, std::pair{"compression", &x.compression},
            std::pair{"sprites", &x.sprites}}) {
        if (!e.contains(key)) continue;
        if (has_tex)
          d_.error(doc(di), ptr + "/" + key, "",
                   fmt::format("\"{}\" applies to mesh exports only", key));
        else
          *field = e[key];
      }
      if (ok) p_.exports.push_back(std::move(x));
    }
  }
};

}  // namespace

Project load_project(const std::filesystem::path& path, Diagnostics& diags,
                     const LoadOptions& options) {
  Project p;
  Loader(p, diags, options).load_root_file(path);
  return p;
}

Project load_project_text(std::string_view text, const std::string& file, Diagnostics& diags,
                          const LoadOptions& options) {
  Project p;
  Loader(p, diags, options).load_root_text(text, file);
  return p;
}

}  // namespace kiln
