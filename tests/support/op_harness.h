// Runs registered ops outside a project: bound inputs, default parameters and
// validated overrides, as the evaluator would supply them.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "baker/graph/derived_cache.h"
#include "baker/graph/graph.h"
#include "baker/graph/hash.h"
#include "baker/graph/value.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"

namespace kiln::test {

// Inputs bound in the order added; `take` moves a value out when nothing else holds it (the test
// released its own handle) and copies it otherwise, like the evaluator.
class TestInputs : public kiln::InputSource {
 public:
  // Binds `value` to declared input `name`, with `hash` as its producer's content hash.
  void add(std::string name, kiln::Value value, kiln::Hash128 hash = {}) {
    entries_.push_back({std::move(name), std::move(value), hash});
  }

  // Number of bound inputs.
  size_t count() const override { return entries_.size(); }
  // The bound value, still owned here; throws std::out_of_range past the end.
  const kiln::Value& peek(size_t i) const override { return entries_.at(i).value; }
  // The value itself when this is its only holder, else a deep copy.
  kiln::Value take(size_t i) override {
    kiln::Value& v = entries_.at(i).value;
    // use_count 1: the test let go of its handle. 0: an empty handle, nothing to copy.
    const bool sole = std::visit([](const auto& p) { return p.use_count() <= 1; }, v);
    if (!sole) return kiln::clone_value(v);
    return std::move(v);
  }
  // The hash given to `add`.
  kiln::Hash128 hash(size_t i) const override { return entries_.at(i).hash; }
  // The declared input name given to `add`.
  const std::string& name(size_t i) const override { return entries_.at(i).name; }
  // Made once per (input index, key) and kept while these inputs live, like the evaluator's
  // cache for one producer.
  std::shared_ptr<const void> derived(
      size_t i, std::string_view key, const std::type_info& type,
      const std::function<std::shared_ptr<const void>()>& make) override {
    (void)entries_.at(i);  // std::out_of_range past the end, like peek
    return derived_.get(std::to_string(i) + ":" + std::string(key), type, make);
  }

 private:
  // One bound input.
  struct Entry {
    std::string name;
    kiln::Value value;
    kiln::Hash128 hash;
  };
  // In the order added.
  std::vector<Entry> entries_;
  // Keyed by "<input index>:<key>".
  kiln::DerivedCache derived_;
};

// Every parameter of `spec` set to its default, as given in the registration.
inline nlohmann::json default_params(const kiln::OpSpec& spec) {
  nlohmann::json j = nlohmann::json::object();
  for (const kiln::ParamSpec& p : spec.params) j[p.name] = p.default_value;
  return j;
}

// Runs registered op `op_name` with its defaults updated by `overrides`, every value validated and
// made canonical by kiln::canonical_param as when building a project graph (std::invalid_argument
// with the message otherwise, also for an unknown parameter). The op sees `op_id` as its id
// (`op_name` when empty) and "." as its project directory; what it logs goes to `log` when given.
// A missing op adds a test failure and throws std::runtime_error.
inline kiln::Value run_op(const std::string& op_name, const nlohmann::json& overrides,
                          TestInputs& inputs, const std::string& op_id = {},
                          std::vector<kiln::OpLogLine>* log = nullptr) {
  const kiln::OpSpec* spec = kiln::Registry::global().find(op_name);
  if (!spec) {
    ADD_FAILURE() << "op " << op_name << " is not registered";
    throw std::runtime_error("op " + op_name + " is not registered");
  }
  if (!overrides.is_null() && !overrides.is_object())
    throw std::invalid_argument(op_name + ": overrides must be an object, found " +
                                overrides.dump());
  nlohmann::json given = default_params(*spec);
  if (overrides.is_object()) {
    for (auto it = overrides.begin(); it != overrides.end(); ++it) {
      if (!spec->find_param(it.key()))
        throw std::invalid_argument(op_name + ": unknown parameter '" + it.key() + "'");
      given[it.key()] = it.value();
    }
  }
  nlohmann::json params = nlohmann::json::object();
  for (const kiln::ParamSpec& p : spec->params) {
    std::string error;
    nlohmann::json value = kiln::canonical_param(p, given.at(p.name), error);
    if (value.is_null())
      throw std::invalid_argument(op_name + ": parameter '" + p.name + "': " + error);
    params[p.name] = std::move(value);
  }
  // Unit tests name their files by absolute temporary paths: the whole file
  // system is in scope (the checks themselves are tested in read_scope_test).
  static const kiln::ReadScope everything("/", {"/"});
  static const kiln::Limits limits;
  kiln::OpContext ctx(params, inputs, ".", op_id.empty() ? op_name : op_id, everything, limits);
  kiln::Value out = spec->run(ctx);
  if (log) *log = ctx.take_log();
  return out;
}

}  // namespace kiln::test
