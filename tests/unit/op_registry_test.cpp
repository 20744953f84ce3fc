// Every registered operator is fully described: the reference (kiln ops), the
// schema and project validation rely on each parameter having a default, a
// documented meaning and a range or a set of values.
#include <string>

#include <gtest/gtest.h>

#include "baker/ops/registry.h"

namespace {

bool numeric(kiln::ParamType t) {
  return t == kiln::ParamType::Int || t == kiln::ParamType::Float || t == kiln::ParamType::Vec2 ||
         t == kiln::ParamType::Vec3;
}

TEST(OpRegistry, EveryOpHasANameVersionDocAndRun) {
  const auto all = kiln::Registry::global().all();
  // Registration is by static initialisers: a linker that drops an op file
  // would shrink this list silently.
  ASSERT_GE(all.size(), 60u);
  for (const kiln::OpSpec* spec : all) {
    EXPECT_FALSE(spec->name.empty());
    EXPECT_GE(spec->version, 1) << spec->name;
    EXPECT_FALSE(spec->doc.empty()) << spec->name;
    EXPECT_TRUE(bool(spec->run)) << spec->name;
  }
}

TEST(OpRegistry, EveryParamHasDefaultDocAndRange) {
  for (const kiln::OpSpec* spec : kiln::Registry::global().all())
    for (const kiln::ParamSpec& p : spec->params) {
      const std::string where = spec->name + "." + p.name;
      EXPECT_FALSE(p.default_value.is_null()) << where;
      EXPECT_FALSE(p.doc.empty()) << where;
      if (numeric(p.type)) {
        EXPECT_TRUE(p.min && p.max) << where;
      }
      if (p.type == kiln::ParamType::Enum) {
        EXPECT_FALSE(p.values.empty()) << where;
      }
    }
}

}  // namespace
