// One test per class of project error: each asserts the reported file, line,
// column, JSON pointer and op id, and the suggestion where there is one.
#include <gtest/gtest.h>

#include "baker/graph/graph.h"
#include "formats/project/project_file.h"
#include "support/temp_dir.h"

namespace kiln {
namespace {

struct Checked {
  Diagnostics diags;
  Project project;
  Graph graph;
};

// Reads and checks a project given as text; positions refer to that text.
std::unique_ptr<Checked> check(const std::string& text) {
  auto c = std::make_unique<Checked>();
  c->project = load_project_text(text, "p.kiln.json", c->diags);
  if (!c->diags.has_errors()) c->graph = build_graph(c->project, Registry::global(), c->diags);
  return c;
}

// The only error (fails the test if there is not exactly one).
const Diagnostic& only_error(const Checked& c) {
  static Diagnostic none;
  std::vector<const Diagnostic*> errors;
  for (const Diagnostic& d : c.diags.all())
    if (d.severity == Severity::Error) errors.push_back(&d);
  EXPECT_EQ(errors.size(), 1u);
  if (errors.size() != 1)
    for (const Diagnostic& d : c.diags.all()) ADD_FAILURE() << d.format();
  return errors.empty() ? none : *errors[0];
}

const Diagnostic& first_error(const Checked& c) {
  static Diagnostic none;
  for (const Diagnostic& d : c.diags.all())
    if (d.severity == Severity::Error) return d;
  ADD_FAILURE() << "expected an error";
  return none;
}

const std::string kHead = "{\"kiln\": 1, \"name\": \"t\",\n";

TEST(ProjectErrors, ValidProjectHasNoDiagnostics) {
  auto c =
      check(kHead +
            "\"ops\": [{\"id\": \"n\", \"op\": \"texture.perlin\", \"params\": {\"seed\": 3}},\n"
            "{\"id\": \"b\", \"op\": \"texture.blur\", \"in\": [\"n\"]}],\n"
            "\"exports\": [{\"name\": \"b\", \"texture\": \"b\"}]}");
  for (const Diagnostic& d : c->diags.all()) ADD_FAILURE() << d.format();
  ASSERT_EQ(c->graph.nodes.size(), 2u);
  EXPECT_EQ(c->graph.nodes[0].id, "n");  // inputs come first
  EXPECT_EQ(c->graph.nodes[1].inputs, std::vector<size_t>{0});
  // Defaults are filled in.
  EXPECT_TRUE(c->graph.nodes[0].params.contains("octaves"));
}

TEST(ProjectErrors, SyntaxErrorNamesLineAndColumn) {
  auto c = check("{\"kiln\": 1,\n  \"name\": \"t\",,\n}");
  const Diagnostic& d = first_error(*c);
  EXPECT_EQ(d.file, "p.kiln.json");
  EXPECT_EQ(d.pos.line, 2);
  EXPECT_EQ(d.pos.col, 15);
  EXPECT_EQ(d.format().rfind("p.kiln.json:2:15: error: ", 0), 0u) << d.format();
}

TEST(ProjectErrors, UnknownTopLevelKeySuggestsTheNearest) {
  auto c = check(kHead + "\"exprots\": []}");
  const Diagnostic& d = first_error(*c);
  EXPECT_EQ(d.pointer, "/exprots");
  EXPECT_EQ(d.pos.line, 2);
  EXPECT_EQ(d.pos.col, 1);
  EXPECT_EQ(d.hint, "did you mean 'exports'?");
}

TEST(ProjectErrors, PackLevelIsRead) {
  auto c = check(kHead + "\"pack\": {\"level\": \"max\"}}");
  for (const Diagnostic& d : c->diags.all()) ADD_FAILURE() << d.format();
  EXPECT_EQ(c->project.pack_level, PackLevel::Max);
  EXPECT_FALSE(check(kHead + "\"pack\": {}}")->project.pack_level.has_value());
  EXPECT_FALSE(check("{\"kiln\": 1, \"name\": \"t\"}")->project.pack_level.has_value());
}

TEST(ProjectErrors, UnknownPackLevelSuggestsTheNearest) {
  auto c = check(kHead + "\"pack\": {\"level\": \"maxx\"}}");
  const Diagnostic& d = only_error(*c);
  EXPECT_EQ(d.file, "p.kiln.json");
  EXPECT_EQ(d.pointer, "/pack/level");
  EXPECT_EQ(d.pos.line, 2);
  EXPECT_EQ(d.pos.col, 19);
  EXPECT_NE(d.message.find("unknown pack level 'maxx' (expected one of 'fast', 'default', 'max')"),
            std::string::npos)
      << d.message;
  EXPECT_EQ(d.hint, "did you mean 'max'?");
  EXPECT_EQ(only_error(*check(kHead + "\"pack\": {\"level\": 19}}")).pointer, "/pack/level");
  EXPECT_EQ(only_error(*check(kHead + "\"pack\": \"max\"}")).pointer, "/pack");
  EXPECT_EQ(only_error(*check(kHead + "\"pack\": {\"levle\": \"max\"}}")).pointer, "/pack/levle");
}

TEST(ProjectErrors, PackLevelInAnIncludedFile) {
  test::TempDir dir;
  dir.write("lib.kiln.json", R"({"kiln": 1, "name": "lib", "pack": {"level": "fast"}})");
  const auto top =
      dir.write("p.kiln.json", R"({"kiln": 1, "name": "p", "include": ["lib.kiln.json"]})");
  Diagnostics diags;
  load_project(top, diags);
  ASSERT_EQ(diags.error_count(), 1u);
  const Diagnostic& d = diags.all()[0];
  EXPECT_EQ(std::filesystem::path(d.file).filename(), "lib.kiln.json");
  EXPECT_EQ(d.pointer, "/pack");
}

TEST(ProjectErrors, WrongFormatVersion) {
  auto c = check("{\"kiln\": 2, \"name\": \"t\"}");
  const Diagnostic& d = first_error(*c);
  EXPECT_EQ(d.pointer, "/kiln");
  EXPECT_EQ(d.pos.col, 10);
  EXPECT_NE(d.message.find("found an integer 2"), std::string::npos) << d.message;
}

TEST(ProjectErrors, UnknownOpSuggestsTheNearest) {
  auto c = check(kHead + "\"ops\": [{\"id\": \"n\", \"op\": \"texture.perlni\"}]}");
  const Diagnostic& d = only_error(*c);
  EXPECT_EQ(d.pointer, "/ops/0/op");
  EXPECT_EQ(d.op_id, "n");
  EXPECT_EQ(d.pos.line, 2);
  EXPECT_EQ(d.pos.col, 27);
  EXPECT_EQ(d.hint, "did you mean 'texture.perlin'?");
}

TEST(ProjectErrors, UnknownParameterSuggestsTheNearest) {
  auto c = check(kHead +
                 "\"ops\": [{\"id\": \"n\", \"op\": \"texture.perlin\",\n"
                 "  \"params\": {\"octavs\": 3}}]}");
  const Diagnostic& d = only_error(*c);
  EXPECT_EQ(d.pointer, "/ops/0/params/octavs");
  EXPECT_EQ(d.op_id, "n");
  EXPECT_EQ(d.pos.line, 3);
  EXPECT_EQ(d.pos.col, 14);
  EXPECT_EQ(d.hint, "did you mean 'octaves'?");
  EXPECT_NE(d.format().find("op 'n': /ops/0/params/octavs: unknown parameter"), std::string::npos)
      << d.format();
}

TEST(ProjectErrors, ParameterOfTheWrongType) {
  auto c = check(kHead +
                 "\"ops\": [{\"id\": \"n\", \"op\": \"texture.perlin\", \"params\": {\"octaves\": "
                 "\"four\"}}]}");
  const Diagnostic& d = only_error(*c);
  EXPECT_EQ(d.pointer, "/ops/0/params/octaves");
  EXPECT_EQ(d.pos.col, 67);
  EXPECT_NE(d.message.find("expected an integer"), std::string::npos) << d.message;
  EXPECT_NE(d.message.find("found a string \"four\""), std::string::npos) << d.message;
}

TEST(ProjectErrors, ParameterOutOfRange) {
  auto c = check(
      kHead +
      "\"ops\": [{\"id\": \"n\", \"op\": \"texture.perlin\", \"params\": {\"octaves\": 99}}]}");
  const Diagnostic& d = only_error(*c);
  EXPECT_EQ(d.pointer, "/ops/0/params/octaves");
  EXPECT_NE(d.message.find("found 99"), std::string::npos) << d.message;
}

TEST(ProjectErrors, EnumValueSuggestsTheNearest) {
  auto c = check(
      kHead +
      "\"ops\": [{\"id\": \"n\", \"op\": \"texture.perlin\", \"params\": {\"mode\": \"ab\"}}]}");
  const Diagnostic& d = only_error(*c);
  EXPECT_EQ(d.pointer, "/ops/0/params/mode");
  EXPECT_EQ(d.hint, "did you mean 'abs'?");
}

TEST(ProjectErrors, ColorsAcceptArraysAndHex) {
  auto c = check(
      kHead +
      "\"ops\": [{\"id\": \"n\", \"op\": \"texture.flat\", \"params\": {\"color\": \"#ff8000\"}},\n"
      "{\"id\": \"m\", \"op\": \"texture.flat\", \"params\": {\"color\": [1, 0.5, 0]}}],\n"
      "\"exports\": [{\"name\": \"a\", \"texture\": \"n\"}, {\"name\": \"b\", \"texture\": "
      "\"m\"}]}");
  EXPECT_FALSE(c->diags.has_errors());
  ASSERT_EQ(c->graph.nodes.size(), 2u);
  EXPECT_EQ(c->graph.nodes[0].params["color"], (nlohmann::json{1.0, 128.0 / 255.0, 0.0, 1.0}));
  EXPECT_EQ(c->graph.nodes[1].params["color"], (nlohmann::json{1.0, 0.5, 0.0, 1.0}));
  auto bad = check(
      kHead +
      "\"ops\": [{\"id\": \"n\", \"op\": \"texture.flat\", \"params\": {\"color\": \"#ff80\"}}]}");
  EXPECT_EQ(only_error(*bad).pointer, "/ops/0/params/color");
}

TEST(ProjectErrors, DanglingInputSuggestsTheNearestId) {
  auto c = check(kHead +
                 "\"ops\": [{\"id\": \"noise\", \"op\": \"texture.perlin\"},\n"
                 "  {\"id\": \"b\", \"op\": \"texture.blur\", \"in\": [\"nosie\"]}]}");
  const Diagnostic& d = only_error(*c);
  EXPECT_EQ(d.pointer, "/ops/1/in/0");
  EXPECT_EQ(d.op_id, "b");
  EXPECT_EQ(d.pos.line, 3);
  EXPECT_EQ(d.pos.col, 44);
  EXPECT_EQ(d.hint, "did you mean 'noise'?");
}

TEST(ProjectErrors, InputTypeMismatch) {
  auto c = check(kHead +
                 "\"ops\": [{\"id\": \"ball\", \"op\": \"mesh.sphere\"},\n"
                 "  {\"id\": \"b\", \"op\": \"texture.blur\", \"in\": [\"ball\"]}]}");
  const Diagnostic& d = only_error(*c);
  EXPECT_EQ(d.pointer, "/ops/1/in/0");
  EXPECT_EQ(d.pos.line, 3);
  EXPECT_NE(d.message.find("expects a texture, but 'ball' (mesh.sphere) makes a mesh"),
            std::string::npos)
      << d.message;
}

TEST(ProjectErrors, TooManyInputs) {
  auto c = check(kHead +
                 "\"ops\": [{\"id\": \"n\", \"op\": \"texture.perlin\"},\n"
                 "  {\"id\": \"b\", \"op\": \"texture.blur\", \"in\": [\"n\", \"n\"]}]}");
  const Diagnostic& d = only_error(*c);
  EXPECT_EQ(d.pointer, "/ops/1/in/1");
  EXPECT_NE(d.message.find("takes 1 input"), std::string::npos) << d.message;
}

TEST(ProjectErrors, MissingRequiredInput) {
  auto c = check(kHead + "\"ops\": [{\"id\": \"b\", \"op\": \"texture.blur\"}]}");
  const Diagnostic& d = only_error(*c);
  EXPECT_EQ(d.pointer, "/ops/0");
  EXPECT_EQ(d.op_id, "b");
  EXPECT_NE(d.message.find("missing input 'in'"), std::string::npos) << d.message;
}

TEST(ProjectErrors, UnknownNamedInputSuggestsTheNearest) {
  auto c = check(kHead +
                 "\"ops\": [{\"id\": \"n\", \"op\": \"texture.perlin\"},\n"
                 "  {\"id\": \"m\", \"op\": \"material\", \"in\": {\"base_colour\": \"n\"}}]}");
  const Diagnostic& d = only_error(*c);
  EXPECT_EQ(d.pointer, "/ops/1/in/base_colour");
  EXPECT_EQ(d.pos.line, 3);
  EXPECT_EQ(d.pos.col, 40);
  EXPECT_EQ(d.hint, "did you mean 'base_color'?");
}

TEST(ProjectErrors, CycleIsPrintedInFull) {
  auto c = check(kHead +
                 "\"ops\": [{\"id\": \"a\", \"op\": \"texture.blur\", \"in\": [\"c\"]},\n"
                 "  {\"id\": \"b\", \"op\": \"texture.blur\", \"in\": [\"a\"]},\n"
                 "  {\"id\": \"c\", \"op\": \"texture.blur\", \"in\": [\"b\"]}],\n"
                 "\"exports\": [{\"name\": \"x\", \"texture\": \"c\"}]}");
  const Diagnostic& d = only_error(*c);
  EXPECT_NE(d.message.find("cycle in the graph: "), std::string::npos) << d.message;
  // Every op of the cycle is named, and the cycle closes on itself.
  for (const char* id : {"a", "b", "c"}) EXPECT_NE(d.message.find(id), std::string::npos);
  std::string chain = d.message.substr(d.message.find(": ") + 2);
  EXPECT_EQ(chain.substr(0, 1), chain.substr(chain.size() - 1)) << chain;
  EXPECT_EQ(std::count(chain.begin(), chain.end(), '>'), 3) << chain;
}

TEST(ProjectErrors, SelfLoopIsACycle) {
  auto c = check(kHead + "\"ops\": [{\"id\": \"a\", \"op\": \"texture.blur\", \"in\": [\"a\"]}]}");
  const Diagnostic& d = first_error(*c);
  EXPECT_NE(d.message.find("cycle in the graph: a -> a"), std::string::npos) << d.message;
}

TEST(ProjectErrors, DuplicateIdNamesTheFirstDefinition) {
  auto c = check(kHead +
                 "\"ops\": [{\"id\": \"n\", \"op\": \"texture.perlin\"},\n"
                 "  {\"id\": \"n\", \"op\": \"texture.flat\"}]}");
  const Diagnostic& d = only_error(*c);
  EXPECT_EQ(d.pointer, "/ops/1/id");
  EXPECT_EQ(d.pos.line, 3);
  EXPECT_NE(d.message.find("first defined at p.kiln.json:2:9"), std::string::npos) << d.message;
}

TEST(ProjectErrors, ExportOfTheWrongType) {
  auto c = check(kHead +
                 "\"ops\": [{\"id\": \"n\", \"op\": \"texture.perlin\"}],\n"
                 "\"exports\": [{\"name\": \"x\", \"mesh\": \"n\"}]}");
  const Diagnostic& d = only_error(*c);
  EXPECT_EQ(d.pointer, "/exports/0/mesh");
  EXPECT_EQ(d.pos.line, 3);
  EXPECT_NE(d.message.find("expects a mesh"), std::string::npos) << d.message;
}

TEST(ProjectErrors, ExportThatNamesNothing) {
  auto c = check(kHead +
                 "\"ops\": [{\"id\": \"ball\", \"op\": \"mesh.sphere\"}],\n"
                 "\"exports\": [{\"name\": \"x\", \"mesh\": \"bal\"}]}");
  const Diagnostic& d = only_error(*c);
  EXPECT_EQ(d.pointer, "/exports/0/mesh");
  EXPECT_EQ(d.hint, "did you mean 'ball'?");
}

TEST(ProjectErrors, ExportMaterialMustBeAMaterial) {
  auto c = check(kHead +
                 "\"ops\": [{\"id\": \"ball\", \"op\": \"mesh.sphere\"}, {\"id\": \"n\", \"op\": "
                 "\"texture.flat\"}],\n"
                 "\"exports\": [{\"name\": \"x\", \"mesh\": \"ball\", \"materials\": [\"n\"]}]}");
  const Diagnostic& d = only_error(*c);
  EXPECT_EQ(d.pointer, "/exports/0/materials/0");
  EXPECT_NE(d.message.find("expects a material"), std::string::npos) << d.message;
}

TEST(ProjectErrors, UnknownProgramSuggestsTheNearest) {
  auto c = check(kHead +
                 "\"ops\": [{\"id\": \"ball\", \"op\": \"mesh.sphere\"}],\n"
                 "\"exports\": [{\"name\": \"x\", \"mesh\": \"ball\", \"program\": \"statc\"}]}");
  const Diagnostic& d = only_error(*c);
  EXPECT_EQ(d.pointer, "/exports/0/program");
  EXPECT_EQ(d.hint, "did you mean 'static'?");
}

TEST(ProjectErrors, ExportNeedsExactlyOneTarget) {
  auto c = check(kHead + "\"exports\": [{\"name\": \"x\"}]}");
  EXPECT_EQ(only_error(*c).pointer, "/exports/0");
}

TEST(ProjectErrors, UnusedOpIsAWarningOnly) {
  auto c = check(kHead +
                 "\"ops\": [{\"id\": \"n\", \"op\": \"texture.perlin\"},\n"
                 "  {\"id\": \"spare\", \"op\": \"texture.flat\"}],\n"
                 "\"exports\": [{\"name\": \"x\", \"texture\": \"n\"}]}");
  EXPECT_FALSE(c->diags.has_errors());
  ASSERT_EQ(c->diags.warning_count(), 1u);
  const Diagnostic& w = c->diags.all()[0];
  EXPECT_EQ(w.op_id, "spare");
  EXPECT_EQ(w.pos.line, 3);
  EXPECT_EQ(w.format().rfind("p.kiln.json:3:3: warning: ", 0), 0u) << w.format();
}

TEST(ProjectErrors, OneRunReportsEveryError) {
  auto c = check(kHead +
                 "\"ops\": [{\"id\": \"n\", \"op\": \"texture.perlin\", \"params\": {\"octaves\": "
                 "0, \"sed\": 1}},\n"
                 "  {\"id\": \"b\", \"op\": \"texture.blurr\"},\n"
                 "  {\"id\": \"c\", \"op\": \"texture.blur\", \"in\": [\"zz\"]}],\n"
                 "\"exports\": [{\"name\": \"x\", \"texture\": \"q\"}]}");
  EXPECT_EQ(c->diags.error_count(), 5u);
}

TEST(ProjectErrors, BadIdAndNameAreRejected) {
  auto c = check(
      "{\"kiln\": 1, \"name\": \"../evil\", \"ops\": [{\"id\": \"9x\", \"op\": "
      "\"texture.flat\"}]}");
  EXPECT_EQ(c->diags.error_count(), 2u);
  EXPECT_EQ(c->diags.all()[0].pointer, "/name");
  EXPECT_EQ(c->diags.all()[1].pointer, "/ops/0/id");
}

TEST(ProjectParams, OneNumberStandsForEveryComponentOfAVector) {
  auto c = check(kHead +
                 "\"ops\": [{\"id\": \"n\", \"op\": \"texture.perlin\"},\n"
                 "{\"id\": \"b\", \"op\": \"texture.blur\", \"in\": [\"n\"], \"params\": "
                 "{\"radius\": 2.5}}],\n"
                 "\"exports\": [{\"name\": \"b\", \"texture\": \"b\"}]}");
  ASSERT_FALSE(c->diags.has_errors());
  EXPECT_EQ(c->graph.nodes[1].params["radius"], (nlohmann::json{2.5, 2.5}));
  auto bad = check(kHead +
                   "\"ops\": [{\"id\": \"b\", \"op\": \"texture.blur\", \"in\": [\"b\"], "
                   "\"params\": {\"radius\": [1, 2, 3]}}]}");
  EXPECT_EQ(first_error(*bad).pointer, "/ops/0/params/radius");
}

TEST(ProjectParams, TheIssueExampleProjectIsValid) {
  auto c = check(R"({
  "kiln": 1,
  "name": "demo",
  "ops": [
    {"id": "noise", "op": "texture.perlin", "params": {"octaves": 5, "seed": 7}},
    {"id": "soft",  "op": "texture.blur", "in": ["noise"], "params": {"radius": 2.5}},
    {"id": "ball",  "op": "mesh.sphere"},
    {"id": "stone", "op": "material", "in": {"base_color": "soft"}}
  ],
  "exports": [
    {"name": "ball", "mesh": "ball", "materials": ["stone"], "program": "static"},
    {"name": "noise_tex", "texture": "noise"}
  ]
})");
  for (const Diagnostic& d : c->diags.all()) ADD_FAILURE() << d.format();
  EXPECT_EQ(c->graph.nodes.size(), 4u);
}

}  // namespace
}  // namespace kiln
