// What ops log reaches the user through a bake: each line a warning on the op
// (or its parameter) in the diagnostics, and the op's "log" in the report.
//
// The ops used here are registered by this file (names "test.*"): no
// production op logs yet.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "baker/bake/bake.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "support/temp_dir.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// A 4x4 texture; logs a line about the op, then one about `strength`.
Value run_notes(OpContext& ctx) {
  ctx.log("412 of 65536 covered texels were reached by no ray");
  ctx.log("clamped to 1", "strength");
  return std::make_shared<Texture>(4, 4);
}

OpSpec notes_spec() {
  OpSpec s;
  s.name = "test.notes";
  s.doc = "A blank texture that logs two lines.";
  s.output = ValueType::texture;
  s.params = {ParamSpec::Real("strength", 1.0, 0.0, 10.0, "Named by the second line.")};
  s.run = run_notes;
  return s;
}

Value run_broken(OpContext& ctx) {
  ctx.log("never shown");
  throw OpError("", "broken on purpose");
}

OpSpec broken_spec() {
  OpSpec s;
  s.name = "test.broken";
  s.doc = "Logs a line, then fails.";
  s.inputs = {{"after", ValueType::texture, false, true}};
  s.output = ValueType::texture;
  s.run = run_broken;
  return s;
}

const OpRegistration notes_reg{notes_spec()};
const OpRegistration broken_reg{broken_spec()};

std::vector<const Diagnostic*> of_severity(const Diagnostics& d, Severity s) {
  std::vector<const Diagnostic*> out;
  for (const Diagnostic& x : d.all())
    if (x.severity == s) out.push_back(&x);
  return out;
}

TEST(BakeLog, LinesBecomeWarningsAndReportEntries) {
  test::TempDir dir;
  const fs::path project = dir.write("p.kiln.json", R"({
  "kiln": 1,
  "name": "p",
  "ops": [
    {"id": "blank", "op": "test.notes"},
    {"id": "lit", "op": "test.notes",
     "params": {"strength": 3}}
  ],
  "exports": [{"name": "a", "texture": "blank"}, {"name": "b", "texture": "lit"}]
}
)");
  BakeOptions opts;
  opts.out_dir = dir.path() / "out";
  opts.threads = 2;
  Diagnostics diags;
  BakeReport r = bake_project(project, opts, diags);
  ASSERT_TRUE(r.ok);
  EXPECT_FALSE(diags.has_errors());
  EXPECT_TRUE(fs::exists(opts.out_dir / "p.kpack"));

  // Ops in node order, each op's lines in the order it logged them.
  std::vector<const Diagnostic*> w = of_severity(diags, Severity::Warning);
  ASSERT_EQ(w.size(), 4u);
  EXPECT_EQ(w[0]->format(), project.string() +
                                ":5:5: warning: op 'blank': /ops/0: test.notes: 412 of 65536 "
                                "covered texels were reached by no ray");
  // A parameter left at its default points at the op.
  EXPECT_EQ(w[1]->format(), project.string() +
                                ":5:5: warning: op 'blank': /ops/0/params/strength: test.notes: "
                                "clamped to 1");
  EXPECT_EQ(w[2]->pointer, "/ops/1");
  EXPECT_EQ(w[2]->op_id, "lit");
  EXPECT_EQ(w[3]->format(), project.string() +
                                ":7:29: warning: op 'lit': /ops/1/params/strength: test.notes: "
                                "clamped to 1");

  ASSERT_EQ(r.ops.size(), 2u);
  EXPECT_EQ(r.ops[1].log.size(), 2u);
  const json report = report_json({r}, 1.0);
  const json& op = report["projects"][0]["ops"][0];
  EXPECT_EQ(op["id"], "blank");
  EXPECT_EQ(op["log"], json::parse(R"([
    {"message": "412 of 65536 covered texels were reached by no ray"},
    {"message": "clamped to 1", "param": "strength"}
  ])"));
  EXPECT_EQ(report["ops"][1]["log"].size(), 2u);
}

TEST(BakeLog, OpsWithoutLinesHaveAnEmptyLog) {
  BakeReport r;
  r.project = "p";
  r.ops.push_back({"a", "texture.solid", "00", 1.0, 16, 16, {}});
  const json report = report_json({r}, 1.0);
  EXPECT_EQ(report["ops"][0]["log"], json::array());
  EXPECT_EQ(report["projects"][0]["ops"][0]["log"], json::array());
}

TEST(BakeLog, LinesOfAFailedOpAreDroppedOthersKept) {
  test::TempDir dir;
  const fs::path project = dir.write("p.kiln.json", R"({
  "kiln": 1,
  "name": "p",
  "ops": [
    {"id": "fine", "op": "test.notes"},
    {"id": "bad", "op": "test.broken", "in": ["fine"]}
  ],
  "exports": [{"name": "a", "texture": "fine"}, {"name": "b", "texture": "bad"}]
}
)");
  BakeOptions opts;
  opts.out_dir = dir.path() / "out";
  opts.threads = 1;
  Diagnostics diags;
  BakeReport r = bake_project(project, opts, diags);
  EXPECT_FALSE(r.ok);
  std::vector<const Diagnostic*> e = of_severity(diags, Severity::Error);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0]->op_id, "bad");
  EXPECT_EQ(e[0]->message, "test.broken failed: broken on purpose");
  // `bad` runs after `fine`, whose lines are reported.
  std::vector<const Diagnostic*> w = of_severity(diags, Severity::Warning);
  ASSERT_EQ(w.size(), 2u);
  for (const Diagnostic* x : w) EXPECT_EQ(x->op_id, "fine") << x->format();
  EXPECT_FALSE(fs::exists(opts.out_dir / "p.kpack"));
}

}  // namespace
}  // namespace kiln
