// What an op's run function sees: its parameters (validated, defaults filled
// in), its inputs, data derived from them that ops share, and ways to report
// errors and notes that name the parameter.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <typeinfo>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "baker/graph/hash.h"
#include "baker/graph/value.h"
#include "formats/io/limits.h"
#include "formats/io/read_scope.h"

namespace kiln {

// Thrown by an op for bad input it could only detect while running. `param`
// names the offending parameter (empty when it is not about one).
class OpError : public std::runtime_error {
 public:
  OpError(std::string param, const std::string& message)
      : std::runtime_error(message), param_(std::move(param)) {}
  const std::string& param() const { return param_; }

 private:
  std::string param_;
};

// A note from an op that is not an error ("412 texels were reached by no
// ray"): the bake reports it as a warning on the op, or on parameter `param`
// when that is set.
struct OpLogLine {
  std::string param;
  std::string message;
};

// Supplies inputs to an op. The evaluator implements it: `take` moves a result
// out when this op is its last consumer and copies it otherwise.
class InputSource {
 public:
  virtual ~InputSource() = default;
  virtual size_t count() const = 0;
  virtual const Value& peek(size_t i) const = 0;
  virtual Value take(size_t i) = 0;
  virtual Hash128 hash(size_t i) const = 0;
  // Name of the declared input that input i was bound to.
  virtual const std::string& name(size_t i) const = 0;
  // The object stored under `key` for input i's producer, made by `make` for
  // the first caller; the contract is OpContext::derived's. `type` is the
  // object's type, so that one key cannot be read as two types.
  virtual std::shared_ptr<const void> derived(
      size_t i, std::string_view key, const std::type_info& type,
      const std::function<std::shared_ptr<const void>()>& make) = 0;
};

class OpContext {
 public:
  // `files` holds the file parameters build_graph resolved; others are
  // resolved through `scope` when asked for. `scope` and `limits` must
  // outlive the context.
  OpContext(const nlohmann::json& params, InputSource& inputs, std::filesystem::path project_dir,
            std::string op_id, const ReadScope& scope, const Limits& limits,
            std::map<std::string, std::filesystem::path> files = {})
      : params_(params),
        inputs_(inputs),
        dir_(std::move(project_dir)),
        id_(std::move(op_id)),
        scope_(scope),
        limits_(limits),
        files_(std::move(files)) {}

  const std::string& op_id() const { return id_; }
  // Where files named inside files may come from (a glTF's buffers), and the
  // caps on what the op may make (SECURITY.md).
  const ReadScope& scope() const { return scope_; }
  const Limits& limits() const { return limits_; }

  int param_int(const char* name) const { return params_.at(name).get<int>(); }
  float param_float(const char* name) const { return params_.at(name).get<float>(); }
  bool param_bool(const char* name) const { return params_.at(name).get<bool>(); }
  std::string param_string(const char* name) const { return params_.at(name).get<std::string>(); }
  glm::vec2 param_vec2(const char* name) const;
  glm::vec3 param_vec3(const char* name) const;
  glm::vec4 param_color(const char* name) const;
  // Resolved against the directory of the project file that declared the
  // op, through scope(): absolute, links followed. Throws OpError naming the
  // parameter when the scope refuses it.
  std::filesystem::path param_file(const char* name) const;

  // Inputs in the order the op declared them (variadic ones expanded in place).
  size_t input_count() const { return inputs_.count(); }
  // Index of the first input bound to declared input `name`, or -1 if absent.
  int input_index(std::string_view name) const;
  const Value& input(size_t i) const { return inputs_.peek(i); }
  Hash128 input_hash(size_t i) const { return inputs_.hash(i); }

  template <class T>
  const T& input_as(size_t i) const {
    return *std::get<std::shared_ptr<T>>(inputs_.peek(i));
  }
  // A result the op may modify: moved when this op is its only remaining
  // consumer, copied otherwise.
  template <class T>
  std::shared_ptr<T> take_as(size_t i) {
    return std::get<std::shared_ptr<T>>(inputs_.take(i));
  }
  // The shared, read-only handle (for values that are referenced, not changed).
  template <class T>
  std::shared_ptr<const T> share_as(size_t i) const {
    return std::get<std::shared_ptr<T>>(inputs_.peek(i));
  }

  // Data derived from input i (an Embree scene of a mesh, say) that every op
  // consuming the same producer shares: the first caller for (the op that
  // produced input i, `key`) runs `make`, concurrent and later callers of the
  // same evaluation get the same object. The evaluator drops it once every
  // consumer of that producer has run (at the end for a root). `make` may run
  // TBB parallel work. If it throws, the exception reaches the op that ran it
  // and nothing is stored; the next caller runs `make` again. It should keep
  // what it needs of the input (a share_as handle, or a copy) rather than
  // pointers into it: a consumer that take_as()s the input may change it in
  // place. One key names one type (std::logic_error otherwise).
  template <class T>
  std::shared_ptr<const T> derived(size_t input, std::string_view key,
                                   const std::function<std::shared_ptr<T>()>& make) {
    std::shared_ptr<const void> p = inputs_.derived(
        input, key, typeid(T), [&]() -> std::shared_ptr<const void> { return make(); });
    return std::static_pointer_cast<const T>(p);
  }

  // Tells the user something that is not an error; `param` optionally names
  // the parameter it is about. Lines keep the order of the calls. Not
  // thread-safe: call it from the op's own thread, not from its parallel
  // work, which also keeps the order deterministic.
  void log(std::string message, std::string param = {});
  // The lines logged so far, moved out (the evaluator takes them after the run).
  std::vector<OpLogLine> take_log() { return std::exchange(log_, {}); }

 private:
  const nlohmann::json& params_;
  InputSource& inputs_;
  std::filesystem::path dir_;
  std::string id_;
  const ReadScope& scope_;
  const Limits& limits_;
  std::map<std::string, std::filesystem::path> files_;
  std::vector<OpLogLine> log_;
};

}  // namespace kiln
