#include "baker/graph/graph.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include <fmt/format.h>

#include "packer/program_kinds.h"

namespace kiln {

using nlohmann::json;
namespace fs = std::filesystem;

const std::vector<std::string>& known_programs() {
  static const std::vector<std::string> programs = [] {
    std::vector<std::string> names;
    for (const ProgramKind& k : kProgramKinds) names.emplace_back(k.name);
    return names;
  }();
  return programs;
}

namespace {

std::string describe(const json& v) {
  std::string s = v.dump();
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  switch (v.type()) {
    case json::value_t::string:
      return "a string " + s;
    case json::value_t::boolean:
      return "a boolean " + s;
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
    case json::value_t::number_float:
      return s;
    case json::value_t::array:
      return "an array of " + std::to_string(v.size());
    case json::value_t::object:
      return "an object";
    default:
      return "null";
  }
}

std::string range_text(const ParamSpec& p) {
  if (p.type == ParamType::Int) return fmt::format("{} to {}", int64_t(*p.min), int64_t(*p.max));
  return fmt::format("{} to {}", *p.min, *p.max);
}

bool in_range(const ParamSpec& p, double v) {
  return (!p.min || v >= *p.min) && (!p.max || v <= *p.max);
}

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// "#rrggbb" or "#rrggbbaa" to four components in [0, 1].
bool parse_hex_color(const std::string& s, json& out) {
  if ((s.size() != 7 && s.size() != 9) || s[0] != '#') return false;
  json c = json::array();
  for (size_t i = 1; i < s.size(); i += 2) {
    int hi = hex_digit(s[i]), lo = hex_digit(s[i + 1]);
    if (hi < 0 || lo < 0) return false;
    c.push_back(double(hi * 16 + lo) / 255.0);
  }
  if (c.size() == 3) c.push_back(1.0);
  out = c;
  return true;
}

}  // namespace

json canonical_param(const ParamSpec& p, const json& v, std::string& error) {
  switch (p.type) {
    case ParamType::Int: {
      // 3.0 is accepted as 3: JSON writers often print whole numbers that way.
      bool whole = v.is_number_integer() ||
                   (v.is_number_float() && std::floor(v.get<double>()) == v.get<double>() &&
                    std::fabs(v.get<double>()) < 9e15);
      if (!whole) {
        error = "expected an integer from " + range_text(p) + ", found " + describe(v);
        return nullptr;
      }
      double d = v.get<double>();
      if (!in_range(p, d)) {
        error = "expected an integer from " + range_text(p) + ", found " + describe(v);
        return nullptr;
      }
      return int64_t(d);
    }
    case ParamType::Float: {
      if (!v.is_number() || !in_range(p, v.get<double>())) {
        error = "expected a number from " + range_text(p) + ", found " + describe(v);
        return nullptr;
      }
      return v.get<double>();
    }
    case ParamType::Bool:
      if (!v.is_boolean()) {
        error = "expected true or false, found " + describe(v);
        return nullptr;
      }
      return v;
    case ParamType::String:
      if (!v.is_string()) {
        error = "expected a string, found " + describe(v);
        return nullptr;
      }
      return v;
    case ParamType::File:
      if (!v.is_string() || v.get<std::string>().empty()) {
        error = "expected a file path (a non-empty string), found " + describe(v);
        return nullptr;
      }
      return v;
    case ParamType::Enum: {
      std::string list;
      for (const auto& s : p.values) list += (list.empty() ? "" : ", ") + s;
      if (!v.is_string() ||
          std::find(p.values.begin(), p.values.end(), v.get<std::string>()) == p.values.end()) {
        error = "expected one of " + list + ", found " + describe(v);
        return nullptr;
      }
      return v;
    }
    case ParamType::Color:
    case ParamType::Vec2:
    case ParamType::Vec3: {
      size_t n = p.type == ParamType::Vec2 ? 2 : p.type == ParamType::Vec3 ? 3 : 4;
      const char* what = p.type == ParamType::Color
                             ? "a colour [r, g, b] or [r, g, b, a] with components from 0 to 1, "
                               "or \"#rrggbb\""
                             : nullptr;
      std::string expected =
          what ? what
               : fmt::format("an array of {} numbers (or one for all) from {}", n, range_text(p));
      json arr = v;
      // One number stands for all components of a vector ("scale": 2).
      if (p.type != ParamType::Color && v.is_number()) {
        arr = json::array();
        for (size_t k = 0; k < n; ++k) arr.push_back(v);
      }
      if (p.type == ParamType::Color && v.is_string()) {
        if (!parse_hex_color(v.get<std::string>(), arr)) {
          error = "expected " + expected + ", found " + describe(v);
          return nullptr;
        }
      }
      bool size_ok =
          arr.is_array() && (arr.size() == n || (p.type == ParamType::Color && arr.size() == 3));
      if (!size_ok) {
        error = "expected " + expected + ", found " + describe(v);
        return nullptr;
      }
      json out = json::array();
      for (const json& c : arr) {
        if (!c.is_number() || !in_range(p, c.get<double>())) {
          error = "expected " + expected + ", found " + describe(v);
          return nullptr;
        }
        out.push_back(c.get<double>());
      }
      if (out.size() < n) out.push_back(1.0);  // colour given without alpha
      return out;
    }
  }
  error = "unsupported parameter type";
  return nullptr;
}

namespace {

class GraphBuilder {
 public:
  GraphBuilder(const Project& p, const Registry& r, Diagnostics& d) : p_(p), r_(r), d_(d) {}

  Graph run() {
    std::vector<std::string> op_names;
    for (const OpSpec* s : r_.all()) op_names.push_back(s->name);
    for (const OpDecl& op : p_.ops) {
      ids_.emplace(op.id, ids_.size());
      all_ids_.push_back(op.id);
    }
    // First pass: resolve each op on its own.
    decls_.resize(p_.ops.size());
    for (size_t i = 0; i < p_.ops.size(); ++i) resolve_op(i, op_names);
    // Exports mark what is used; then order what the graph holds.
    std::vector<ResolvedExport> exports = resolve_exports();
    Graph g;
    g.scope = p_.scope;
    g.limits = p_.limits;
    if (!order_nodes(g)) return g;
    remap_exports(g, exports);
    warn_unused();
    hash_nodes(g);
    return g;
  }

 private:
  struct Pending {
    const OpSpec* spec = nullptr;
    json params;
    std::vector<size_t> inputs;  // op indices
    std::vector<std::string> input_names;
    std::vector<std::string> input_ptrs;    // where each link is written
    std::map<std::string, fs::path> files;  // resolved file parameters
    bool ok = false;
  };

  const Project& p_;
  const Registry& r_;
  Diagnostics& d_;
  std::unordered_map<std::string, size_t> ids_;
  std::vector<std::string> all_ids_;
  std::vector<Pending> decls_;
  std::vector<bool> used_;
  std::vector<size_t> order_index_;  // op index -> node index

  const JsonDocument& doc(const OpDecl& op) const { return p_.doc_of(op); }

  void resolve_op(size_t i, const std::vector<std::string>& op_names) {
    const OpDecl& op = p_.ops[i];
    Pending& pend = decls_[i];
    pend.spec = r_.find(op.op);
    if (!pend.spec) {
      d_.error(doc(op), op.pointer + "/op", op.id, fmt::format("unknown operator '{}'", op.op),
               did_you_mean(op.op, op_names));
      return;
    }
    bool ok = resolve_params(op, pend);
    ok = resolve_inputs(op, pend) && ok;
    pend.ok = ok;
  }

  bool resolve_params(const OpDecl& op, Pending& pend) {
    const OpSpec& spec = *pend.spec;
    bool ok = true;
    std::vector<std::string> names;
    for (const ParamSpec& ps : spec.params) names.push_back(ps.name);
    for (auto it = op.params.begin(); it != op.params.end(); ++it) {
      if (!spec.find_param(it.key())) {
        std::string list;
        for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
        d_.key_error(doc(op), json_pointer_append(op.pointer + "/params", it.key()), op.id,
                     fmt::format("unknown parameter '{}' of {} (it has: {})", it.key(), spec.name,
                                 list.empty() ? "no parameters" : list),
                     did_you_mean(it.key(), names));
        ok = false;
      }
    }
    pend.params = json::object();
    for (const ParamSpec& ps : spec.params) {
      auto it = op.params.find(ps.name);
      const json& given = it != op.params.end() ? *it : ps.default_value;
      std::string err;
      json value = canonical_param(ps, given, err);
      if (value.is_null()) {
        std::string ptr = json_pointer_append(op.pointer + "/params", ps.name);
        if (it == op.params.end()) err = "default value is invalid: " + err;  // registry bug
        std::string hint;
        if (ps.type == ParamType::Enum && given.is_string())
          hint = did_you_mean(given.get<std::string>(), ps.values);
        d_.error(doc(op), ptr, op.id, fmt::format("parameter '{}': {}", ps.name, err), hint);
        ok = false;
        continue;
      }
      if (ps.type == ParamType::File) {
        const std::string written = value.get<std::string>();
        const std::string ptr = json_pointer_append(op.pointer + "/params", ps.name);
        fs::path full;
        try {
          full = resolve_file_param(ps, op, written);
        } catch (const PathError& e) {
          d_.error(doc(op), ptr, op.id,
                   fmt::format("parameter '{}': file \"{}\": {}", ps.name, written, e.what()));
          ok = false;
          continue;
        }
        std::error_code ec;
        if (!fs::is_regular_file(full, ec)) {
          d_.error(doc(op), ptr, op.id,
                   fmt::format("parameter '{}': file \"{}\" {}", ps.name, written,
                               fs::exists(full, ec) ? "is not a regular file" : "does not exist"));
          ok = false;
        }
        pend.files[ps.name] = full;
      }
      pend.params[ps.name] = value;
    }
    return ok;
  }

  // A file parameter's file. A default that is an absolute path names a file
  // kiln itself relies on (texture.text's DejaVu font), read wherever it is;
  // everything a project writes goes through the project's ReadScope.
  fs::path resolve_file_param(const ParamSpec& ps, const OpDecl& op,
                              const std::string& written) const {
    if (ps.default_value == written && fs::path(written).is_absolute()) return written;
    return p_.scope.resolve(p_.doc_dirs[op.doc], written);
  }

  std::string input_list(const OpSpec& spec) const {
    std::string list;
    for (const InputSpec& in : spec.inputs)
      list += (list.empty() ? "" : ", ") + in.name + " (" + value_type_name(in.type) +
              (in.variadic ? ", any number" : "") + (in.optional ? ", optional" : "") + ")";
    return list.empty() ? "no inputs" : list;
  }

  // Binds links to declared inputs; checks names, counts and that ids exist.
  bool resolve_inputs(const OpDecl& op, Pending& pend) {
    const OpSpec& spec = *pend.spec;
    bool ok = true;
    // Per declared input, the links bound to it.
    std::vector<std::vector<const InputLink*>> bound(spec.inputs.size());
    if (op.named_inputs) {
      std::vector<std::string> names;
      for (const InputSpec& in : spec.inputs) names.push_back(in.name);
      for (const InputLink& l : op.inputs) {
        int k = spec.find_input(l.name);
        if (k < 0) {
          d_.key_error(doc(op), json_pointer_append(op.pointer + "/in", l.name), op.id,
                       fmt::format("unknown input '{}' of {} (it takes: {})", l.name, spec.name,
                                   input_list(spec)),
                       did_you_mean(l.name, names));
          ok = false;
          continue;
        }
        bound[size_t(k)].push_back(&l);
      }
      for (size_t k = 0; k < spec.inputs.size(); ++k) {
        if (bound[k].size() > 1 && !spec.inputs[k].variadic) {
          d_.error(doc(op), bound[k][1]->pointer, op.id,
                   fmt::format("input '{}' of {} takes one op, found {}", spec.inputs[k].name,
                               spec.name, bound[k].size()));
          ok = false;
        }
      }
    } else {
      // Positional: in declared order; a variadic last input takes the rest.
      size_t k = 0;
      for (const InputLink& l : op.inputs) {
        if (k >= spec.inputs.size()) {
          d_.error(
              doc(op), l.pointer, op.id,
              fmt::format("{} takes {} input{} ({}), found {}", spec.name, spec.inputs.size(),
                          spec.inputs.size() == 1 ? "" : "s", input_list(spec), op.inputs.size()));
          ok = false;
          break;
        }
        bound[k].push_back(&l);
        if (!spec.inputs[k].variadic) ++k;
      }
    }
    for (size_t k = 0; k < spec.inputs.size(); ++k) {
      const InputSpec& in = spec.inputs[k];
      if (bound[k].empty() && !in.optional) {
        d_.error(doc(op), op.inputs.empty() ? op.pointer : op.pointer + "/in", op.id,
                 fmt::format("missing input '{}' ({}) of {} (it takes: {})", in.name,
                             value_type_name(in.type), spec.name, input_list(spec)));
        ok = false;
      }
      for (const InputLink* l : bound[k]) {
        auto it = ids_.find(l->id);
        if (it == ids_.end()) {
          d_.error(doc(op), l->pointer, op.id,
                   fmt::format("input '{}' names no op: '{}'", in.name, l->id),
                   did_you_mean(l->id, all_ids_));
          ok = false;
          continue;
        }
        pend.inputs.push_back(it->second);
        pend.input_names.push_back(in.name);
        pend.input_ptrs.push_back(l->pointer);
      }
    }
    return ok;
  }

  // Type checks need the producers resolved, so they run after all ops.
  bool check_input_types(size_t i) {
    const OpDecl& op = p_.ops[i];
    Pending& pend = decls_[i];
    bool ok = true;
    for (size_t j = 0; j < pend.inputs.size(); ++j) {
      const Pending& prod = decls_[pend.inputs[j]];
      const InputSpec* in = &pend.spec->inputs[size_t(pend.spec->find_input(pend.input_names[j]))];
      const std::string& ptr = pend.input_ptrs[j];
      if (prod.spec && prod.spec->output != in->type) {
        d_.error(doc(op), ptr, op.id,
                 fmt::format("input '{}' of {} expects a {}, but '{}' ({}) makes a {}", in->name,
                             pend.spec->name, value_type_name(in->type), p_.ops[pend.inputs[j]].id,
                             prod.spec->name, value_type_name(prod.spec->output)));
        ok = false;
      }
    }
    return ok;
  }

  std::vector<ResolvedExport> resolve_exports() {
    used_.assign(p_.ops.size(), false);
    for (size_t i = 0; i < p_.ops.size(); ++i)
      if (decls_[i].spec && !check_input_types(i)) decls_[i].ok = false;
    std::vector<ResolvedExport> out;
    for (const ExportDecl& x : p_.exports) {
      const JsonDocument& xd = *p_.docs[x.doc];
      ResolvedExport r;
      r.decl = x;
      bool ok = true;
      bool is_mesh = !x.mesh.empty();
      const std::string& target = is_mesh ? x.mesh : x.texture;
      std::string tptr = x.pointer + (is_mesh ? "/mesh" : "/texture");
      ok = resolve_ref(xd, tptr, x.name, target, is_mesh ? ValueType::mesh : ValueType::texture,
                       r.node) &&
           ok;
      for (size_t k = 0; k < x.materials.size(); ++k) {
        size_t m = 0;
        if (resolve_ref(xd, json_pointer_append(x.pointer + "/materials", k), x.name,
                        x.materials[k], ValueType::material, m))
          r.materials.push_back(m);
        else
          ok = false;
      }
      if (is_mesh && std::find(known_programs().begin(), known_programs().end(), x.program) ==
                         known_programs().end()) {
        std::string list;
        for (const auto& s : known_programs()) list += (list.empty() ? "" : ", ") + s;
        d_.error(
            xd, x.pointer + "/program", "",
            fmt::format("export '{}': unknown program '{}' (known: {})", x.name, x.program, list),
            did_you_mean(x.program, known_programs()));
        ok = false;
      }
      if (ok) out.push_back(r);
    }
    return out;
  }

  bool resolve_ref(const JsonDocument& xd, const std::string& ptr, const std::string& export_name,
                   const std::string& id, ValueType want, size_t& node) {
    auto it = ids_.find(id);
    if (it == ids_.end()) {
      d_.error(xd, ptr, "", fmt::format("export '{}' names no op: '{}'", export_name, id),
               did_you_mean(id, all_ids_));
      return false;
    }
    mark_used(it->second);
    const Pending& pend = decls_[it->second];
    if (pend.spec && pend.spec->output != want) {
      d_.error(xd, ptr, "",
               fmt::format("export '{}' expects a {}, but '{}' ({}) makes a {}", export_name,
                           value_type_name(want), id, pend.spec->name,
                           value_type_name(pend.spec->output)));
      return false;
    }
    node = it->second;
    return pend.spec != nullptr;
  }

  void mark_used(size_t i) {
    std::vector<size_t> stack{i};
    while (!stack.empty()) {
      size_t k = stack.back();
      stack.pop_back();
      if (used_[k]) continue;
      used_[k] = true;
      for (size_t in : decls_[k].inputs) stack.push_back(in);
    }
  }

  // Depth-first topological order of every op; reports each cycle once.
  bool order_nodes(Graph& g) {
    enum Mark : uint8_t { White, Grey, Black };
    std::vector<Mark> mark(p_.ops.size(), White);
    std::vector<size_t> order;
    bool acyclic = true;
    for (size_t root = 0; root < p_.ops.size(); ++root) {
      if (mark[root] != White) continue;
      // Iterative DFS: (node, next input index); the stack is the current path.
      std::vector<std::pair<size_t, size_t>> stack{{root, 0}};
      mark[root] = Grey;
      while (!stack.empty()) {
        auto& [n, next] = stack.back();
        if (next < decls_[n].inputs.size()) {
          size_t in = decls_[n].inputs[next++];
          if (mark[in] == White) {
            mark[in] = Grey;
            stack.push_back({in, 0});
          } else if (mark[in] == Grey) {
            report_cycle(stack, in);
            acyclic = false;
          }
          continue;
        }
        mark[n] = Black;
        order.push_back(n);
        stack.pop_back();
      }
    }
    bool all_ok = acyclic && !d_.has_errors();
    if (!all_ok) return false;
    order_index_.assign(p_.ops.size(), 0);
    for (size_t k = 0; k < order.size(); ++k) order_index_[order[k]] = k;
    g.nodes.resize(order.size());
    for (size_t k = 0; k < order.size(); ++k) {
      const OpDecl& op = p_.ops[order[k]];
      Pending& pend = decls_[order[k]];
      GraphNode& n = g.nodes[k];
      n.id = op.id;
      n.spec = pend.spec;
      n.params = std::move(pend.params);
      for (size_t in : pend.inputs) n.inputs.push_back(order_index_[in]);
      n.input_names = pend.input_names;
      n.dir = p_.doc_dirs[op.doc];
      n.files = std::move(pend.files);
      n.doc = op.doc;
      n.pointer = op.pointer;
    }
    return true;
  }

  void report_cycle(const std::vector<std::pair<size_t, size_t>>& path, size_t back_to) {
    size_t start = 0;
    while (path[start].first != back_to) ++start;
    // Data flows from input to consumer, so print the cycle in that direction.
    std::string chain = p_.ops[back_to].id;
    for (size_t k = path.size(); k-- > start;) chain += " -> " + p_.ops[path[k].first].id;
    const OpDecl& op = p_.ops[back_to];
    d_.error(doc(op), op.pointer + "/in", op.id, "cycle in the graph: " + chain);
  }

  void remap_exports(Graph& g, std::vector<ResolvedExport>& exports) {
    for (ResolvedExport& r : exports) {
      r.node = order_index_[r.node];
      for (size_t& m : r.materials) m = order_index_[m];
    }
    g.exports = std::move(exports);
  }

  void warn_unused() {
    for (size_t i = 0; i < p_.ops.size(); ++i)
      if (!used_[i])
        d_.warning(doc(p_.ops[i]), p_.ops[i].pointer, p_.ops[i].id,
                   "op is not used by any export (it will not run)");
  }

  void hash_nodes(Graph& g) {
    for (GraphNode& n : g.nodes) {
      Hasher h;
      h.add(n.spec->name);
      h.add(uint64_t(n.spec->version));
      h.add(n.params.dump());  // keys sorted, numbers in canonical form
      // A file parameter's content matters, not just its name.
      for (const ParamSpec& ps : n.spec->params) {
        if (ps.type != ParamType::File) continue;
        auto f = n.files.find(ps.name);
        if (f != n.files.end()) h.add_file(f->second.string());
      }
      for (size_t k = 0; k < n.inputs.size(); ++k) {
        h.add(n.input_names[k]);
        h.add(g.nodes[n.inputs[k]].hash);
      }
      n.hash = h.finish();
    }
  }
};

}  // namespace

Graph build_graph(const Project& project, const Registry& registry, Diagnostics& diags) {
  return GraphBuilder(project, registry, diags).run();
}

}  // namespace kiln
