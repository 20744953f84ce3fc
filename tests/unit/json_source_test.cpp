#include "formats/project/json_source.h"

#include <gtest/gtest.h>

namespace kiln {
namespace {

TEST(JsonSource, RecordsLineAndColumnOfEveryValueAndKey) {
  JsonDocument doc;
  ASSERT_FALSE(parse_json("{\n  \"a\": [1,\n    {\"b\": true}],\n  \"c\": \"x\"\n}", doc));
  EXPECT_EQ(doc.at("").line, 1);
  EXPECT_EQ(doc.at("/a").line, 2);
  EXPECT_EQ(doc.at("/a").col, 8);
  EXPECT_EQ(doc.at("/a/1/b").line, 3);
  EXPECT_EQ(doc.at("/a/1/b").col, 11);
  EXPECT_EQ(doc.key_at("/c").line, 4);
  EXPECT_EQ(doc.key_at("/c").col, 3);
  EXPECT_EQ(doc.value["a"][1]["b"], true);
}

TEST(JsonSource, MissingPointerFallsBackToNearestAncestor) {
  JsonDocument doc;
  ASSERT_FALSE(parse_json("{\"a\":\n {\"b\": 1}}", doc));
  EXPECT_EQ(doc.at("/a/zzz").line, 2);
  EXPECT_EQ(doc.at("/a/zzz").col, 2);
}

TEST(JsonSource, ColumnsCountCharactersNotBytes) {
  JsonDocument doc;
  ASSERT_FALSE(parse_json("{\"\xc3\xa9t\xc3\xa9\": 1, \"x\": 2}", doc));
  EXPECT_EQ(doc.key_at("/x").col, 12);
}

TEST(JsonSource, SyntaxErrorsCarryTheirPosition) {
  JsonDocument doc;
  auto err = parse_json("{\n  \"a\": 1,\n  \"b\": tru\n}", doc);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->pos.line, 3);
  EXPECT_EQ(err->pos.col, 8);
  EXPECT_NE(err->message.find("expected a JSON value"), std::string::npos);
}

TEST(JsonSource, RejectsDuplicateKeysAtTheSecondKey) {
  JsonDocument doc;
  auto err = parse_json("{\"a\": 1,\n \"a\": 2}", doc);
  ASSERT_TRUE(err);
  EXPECT_EQ(err->pos.line, 2);
  EXPECT_EQ(err->pos.col, 2);
  EXPECT_NE(err->message.find("duplicate"), std::string::npos);
}

TEST(JsonSource, RejectsInvalidUtf8AndBadEscapes) {
  JsonDocument doc;
  EXPECT_TRUE(parse_json("[\"\xff\"]", doc));
  EXPECT_TRUE(parse_json("[\"\xc3\"]", doc));
  EXPECT_TRUE(parse_json("[\"\\ud800\"]", doc));
  EXPECT_TRUE(parse_json("[\"\\q\"]", doc));
  EXPECT_TRUE(parse_json("[\"a\nb\"]", doc));
  EXPECT_FALSE(parse_json("[\"\\ud83d\\ude00\"]", doc));
  EXPECT_EQ(doc.value[0].get<std::string>(), "\xf0\x9f\x98\x80");
}

TEST(JsonSource, RejectsTrailingContentAndDeepNesting) {
  JsonDocument doc;
  EXPECT_TRUE(parse_json("{} {}", doc));
  std::string deep(100, '[');
  deep += std::string(100, ']');
  auto err = parse_json(deep, doc);
  ASSERT_TRUE(err);
  EXPECT_NE(err->message.find("nesting"), std::string::npos);
  EXPECT_FALSE(parse_json(std::string(60, '[') + std::string(60, ']'), doc));
}

TEST(JsonSource, RejectsOversizedText) {
  JsonDocument doc;
  JsonLimits limits;
  limits.max_bytes = 10;
  EXPECT_TRUE(parse_json("[1,2,3,4,5,6,7]", doc, limits));
}

TEST(JsonSource, NumbersKeepIntegersIntegral) {
  JsonDocument doc;
  ASSERT_FALSE(parse_json("[1, -2, 2.5, 1e3, 99999999999999999999]", doc));
  EXPECT_TRUE(doc.value[0].is_number_integer());
  EXPECT_TRUE(doc.value[1].is_number_integer());
  EXPECT_TRUE(doc.value[2].is_number_float());
  EXPECT_TRUE(doc.value[3].is_number_float());
  EXPECT_TRUE(doc.value[4].is_number_float());
  EXPECT_TRUE(parse_json("[1e999]", doc));
  EXPECT_TRUE(parse_json("[01]", doc));
  EXPECT_TRUE(parse_json("[1.]", doc));
}

TEST(JsonSource, PointerTokensAreEscaped) {
  EXPECT_EQ(json_pointer_append("/a", "b/c~d"), "/a/b~1c~0d");
  EXPECT_EQ(json_pointer_append("", size_t(3)), "/3");
}

}  // namespace
}  // namespace kiln
