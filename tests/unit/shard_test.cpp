// Splitting exports into shares (kiln bake --shard): parsing, costs, balance.
#include "baker/bake/shard.h"

#include <fstream>

#include <gtest/gtest.h>

#include "formats/project/project_file.h"
#include "support/temp_dir.h"

namespace kiln {
namespace {

TEST(Shard, ParsesKOfN) {
  ASSERT_TRUE(parse_shard("1/1"));
  EXPECT_EQ(parse_shard("2/5")->index, 2u);
  EXPECT_EQ(parse_shard("2/5")->count, 5u);
  for (const char* bad : {"", "1", "0/2", "3/2", "1/0", "a/b", "1/2x", " 1/2", "-1/2", "1/5000"})
    EXPECT_FALSE(parse_shard(bad)) << bad;
}

std::vector<ShardUnit> units_of(const std::vector<double>& costs) {
  std::vector<ShardUnit> u;
  for (size_t i = 0; i < costs.size(); ++i) u.push_back({0, i, costs[i]});
  return u;
}

std::vector<size_t> exports_of(const std::vector<ShardUnit>& units) {
  std::vector<size_t> out;
  for (const ShardUnit& u : units) out.push_back(u.export_index);
  return out;
}

TEST(Shard, EveryUnitGoesToExactlyOneShare) {
  const std::vector<ShardUnit> units = units_of({5, 1, 1, 3, 2, 2, 8, 1, 1, 4});
  for (size_t n = 1; n <= 12; ++n) {
    std::vector<int> seen(units.size(), 0);
    for (size_t k = 1; k <= n; ++k)
      for (size_t x : exports_of(shard_units(units, {k, n}))) ++seen[x];
    for (size_t i = 0; i < units.size(); ++i) EXPECT_EQ(seen[i], 1) << "unit " << i << " n " << n;
  }
}

TEST(Shard, LargestCostsAreSpreadFirst) {
  // 8 alone balances 4+3+1 against 8: greedy by cost puts 8 on one share.
  const std::vector<ShardUnit> units = units_of({1, 8, 3, 4});
  EXPECT_EQ(exports_of(shard_units(units, {1, 2})), (std::vector<size_t>{1}));
  EXPECT_EQ(exports_of(shard_units(units, {2, 2})), (std::vector<size_t>{0, 2, 3}));
  // Equal costs go round in run order.
  const std::vector<ShardUnit> same = units_of({1, 1, 1, 1, 1});
  EXPECT_EQ(exports_of(shard_units(same, {1, 2})), (std::vector<size_t>{0, 2, 4}));
  EXPECT_EQ(exports_of(shard_units(same, {2, 2})), (std::vector<size_t>{1, 3}));
}

class ShardCosts : public ::testing::Test {
 protected:
  void SetUp() override {
    project_path = dir.path() / "p.kiln.json";
    std::ofstream(project_path) << R"({
  "kiln": 1, "name": "p",
  "ops": [
    {"id": "noise", "op": "texture.perlin", "params": {"width": 16, "height": 16}},
    {"id": "soft", "op": "texture.blur", "in": ["noise"], "params": {"radius": 1}},
    {"id": "bricks", "op": "texture.bricks", "params": {"width": 16, "height": 16}},
    {"id": "mat", "op": "material", "in": {"base_color": "bricks"}},
    {"id": "ball", "op": "mesh.sphere"}
  ],
  "exports": [
    {"name": "soft", "texture": "soft"},
    {"name": "bricks", "texture": "bricks"},
    {"name": "ball", "mesh": "ball", "materials": ["mat"]}
  ]
})";
    Diagnostics d;
    Project project = load_project(project_path, d);
    ASSERT_FALSE(d.has_errors());
    graph = build_graph(project, Registry::global(), d);
    ASSERT_FALSE(d.has_errors());
  }
  test::TempDir dir;
  std::filesystem::path project_path;
  Graph graph;
};

TEST_F(ShardCosts, AnExportCostsItsWholeConeOfOps) {
  const OpCosts costs{{{"p", "noise"}, 10.0}, {{"p", "soft"}, 5.0}, {{"p", "mat"}, 2.0}};
  EXPECT_DOUBLE_EQ(export_cost(graph, "p", 0, costs, 100.0), 15.0);   // soft <- noise
  EXPECT_DOUBLE_EQ(export_cost(graph, "p", 1, costs, 100.0), 100.0);  // bricks, unknown
  EXPECT_DOUBLE_EQ(export_cost(graph, "p", 2, costs, 100.0), 202.0);  // ball, mat <- bricks
  // Another project's costs do not count.
  EXPECT_DOUBLE_EQ(export_cost(graph, "q", 0, costs, 1.0), 2.0);
  EXPECT_DOUBLE_EQ(unknown_op_cost(costs), 17.0 / 3.0);
  EXPECT_DOUBLE_EQ(unknown_op_cost({}), 1.0);
}

TEST_F(ShardCosts, ReportsGiveTheTimesOfOpsThatRanAndTheLargestWins) {
  const auto report = dir.path() / "r.json";
  std::ofstream(report) << R"({"kiln_report": 1, "projects": [{"name": "p", "ops": [
    {"id": "noise", "ms": 10.0, "cached": false},
    {"id": "soft", "ms": 0.5, "cached": true}]}]})";
  const auto second = dir.path() / "r2.json";
  std::ofstream(second) << R"({"kiln_report": 1, "projects": [{"name": "p", "ops": [
    {"id": "noise", "ms": 30.0, "cached": false}]}]})";
  OpCosts costs;
  read_op_costs(report, costs);
  read_op_costs(second, costs);
  EXPECT_EQ(costs, (OpCosts{{{"p", "noise"}, 30.0}}));
}

TEST_F(ShardCosts, FilesThatAreNotReportsAreErrorsNamingThem) {
  const auto bad = dir.path() / "bad.json";
  std::ofstream(bad) << R"({"projects": 3})";
  OpCosts costs;
  for (const auto& f : {bad, dir.path() / "missing.json"}) {
    try {
      read_op_costs(f, costs);
      FAIL() << f;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(f.string()), std::string::npos) << e.what();
    }
  }
  const auto wrong = dir.path() / "wrong.json";
  std::ofstream(wrong) << R"({"kiln_report": 1, "projects": [{"name": "p", "ops": [{"id": 3}]}]})";
  EXPECT_THROW(read_op_costs(wrong, costs), std::runtime_error);
}

TEST_F(ShardCosts, PlanCoversEveryExportOnceAndSkipsBrokenProjects) {
  const auto broken = dir.path() / "broken.kiln.json";
  std::ofstream(broken) << "{";
  std::vector<int> seen(3, 0);
  for (size_t k = 1; k <= 2; ++k) {
    const auto plan = plan_shard({project_path, broken}, kiln::LoadOptions{}, {k, 2}, {});
    ASSERT_EQ(plan.size(), 2u);
    EXPECT_TRUE(plan[1].empty());
    for (size_t x : plan[0]) ++seen.at(x);
  }
  EXPECT_EQ(seen, (std::vector<int>{1, 1, 1}));
}

}  // namespace
}  // namespace kiln
