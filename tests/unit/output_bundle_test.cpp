#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "baker/bake/output_bundle.h"
#include "baker/cache/result_store.h"
#include "baker/mesh/primitives.h"
#include "packer/pack_records.h"
#include "packer/program_static.h"

namespace {

kiln::OutputBundle sample() {
  kiln::OutputBundle b;
  b.files.push_back({"a.kpack", 7, {1, 2, 3}});
  b.files.push_back({"b.glb", 0, {}});
  b.files.push_back({"c.png", 1, std::vector<uint8_t>(1000, 9)});
  kiln::PreviewBounds bounds;
  bounds.valid = true;
  bounds.min = {-1, -2, -3};
  bounds.max = {4, 5, 6.5f};
  b.export_bounds = {bounds, {}};
  b.scene_bounds = bounds;
  b.warnings.push_back({0, "/ops/2", "nmap", "texture.bake: 3 texels"});
  kiln::OpReport op;
  op.id = "nmap";
  op.op = "texture.bake";
  op.hash = "00ff";
  op.output_bytes = 42;
  op.log = {{"samples", "a note"}};
  b.ops.push_back(op);
  return b;
}

TEST(OutputBundle, RoundTripsFilesBoundsWarningsAndOps) {
  std::string why;
  const std::optional<kiln::OutputBundle> b =
      kiln::decode_output_bundle(kiln::encode_output_bundle(sample()), why);
  ASSERT_TRUE(b) << why;
  ASSERT_EQ(b->files.size(), 3u);
  EXPECT_EQ(b->files[0].name, "a.kpack");
  EXPECT_EQ(b->files[0].owner, 7u);
  EXPECT_EQ(b->files[0].bytes, (std::vector<uint8_t>{1, 2, 3}));
  EXPECT_TRUE(b->files[1].bytes.empty());
  EXPECT_EQ(b->files[2].bytes, std::vector<uint8_t>(1000, 9));
  ASSERT_EQ(b->export_bounds.size(), 2u);
  EXPECT_TRUE(b->export_bounds[0].valid);
  EXPECT_EQ(b->export_bounds[0].max.z, 6.5f);
  EXPECT_FALSE(b->export_bounds[1].valid);
  ASSERT_EQ(b->warnings.size(), 1u);
  EXPECT_EQ(b->warnings[0].pointer, "/ops/2");
  ASSERT_EQ(b->ops.size(), 1u);
  EXPECT_TRUE(b->ops[0].cached);
  EXPECT_EQ(b->ops[0].log.at(0).param, "samples");
}

TEST(OutputBundle, RejectsTruncatedBytesAndNamesOutsideTheOutputDirectory) {
  const std::vector<uint8_t> bytes = kiln::encode_output_bundle(sample());
  std::string why;
  for (size_t n : {size_t(0), size_t(7), size_t(20), bytes.size() - 1})
    EXPECT_FALSE(kiln::decode_output_bundle(std::span(bytes).first(n), why)) << n;
  std::vector<uint8_t> longer = bytes;
  longer.push_back(0);
  EXPECT_FALSE(kiln::decode_output_bundle(longer, why));
  for (const char* name : {"../evil", "sub/file", "", ".."}) {
    kiln::OutputBundle b = sample();
    b.files[0].name = name;
    EXPECT_FALSE(kiln::decode_output_bundle(kiln::encode_output_bundle(b), why)) << name;
  }
}

TEST(OutputBundle, KeyChangesWithPreviewOptionsAndPackLevel) {
  using kiln::PackLevel;
  kiln::Graph g;
  kiln::BakeOptions a, b;
  b.preview.draco = true;
  auto key = [&](const char* name, const kiln::BakeOptions& o, PackLevel level) {
    return kiln::output_bundle_key(g, name, o, level);
  };
  EXPECT_NE(key("p", a, PackLevel::Default), key("p", b, PackLevel::Default));
  EXPECT_NE(key("p", a, PackLevel::Default), key("q", a, PackLevel::Default));
  EXPECT_EQ(key("p", a, PackLevel::Default), key("p", a, PackLevel::Default));
  // A pack of one level is never taken for another's.
  EXPECT_NE(key("p", a, PackLevel::Default), key("p", a, PackLevel::Max));
  EXPECT_NE(key("p", a, PackLevel::Default), key("p", a, PackLevel::Fast));
  EXPECT_NE(key("p", a, PackLevel::Fast), key("p", a, PackLevel::Max));
}

kiln::ExportEntry sample_export() {
  kiln::ProgramOptions o;
  o.attributes = {"position", "normal", "uv0"};
  kiln::ExportEntry e;
  e.geobuffers = kiln::build_static(kiln::make_sphere(1.0f, 8, 4), o);
  static const kiln::Material material;
  const kiln::PreviewSource source{"ball",        "static",    "op", "hash",
                                   &e.geobuffers, {&material}, false};
  e.preview = kiln::encode_preview_mesh(source, {});
  return e;
}

// The GLB of `entry`'s preview mesh placed alone, as a bake writes it.
std::vector<uint8_t> preview_glb(const kiln::ExportEntry& entry) {
  static const kiln::Material material;
  const kiln::PreviewSource source{"ball",      "static", "op", "hash", &entry.geobuffers,
                                   {&material}, false};
  const kiln::PreviewImages images;
  kiln::PreviewBuilder b("ball", images);
  b.add(source, entry.preview);
  return kiln::build_glb(b.document());
}

TEST(ExportEntry, RoundTripsGeoBuffersAndThePreviewMesh) {
  const kiln::ExportEntry e = sample_export();
  std::string why;
  std::optional<kiln::ExportEntry> back =
      kiln::decode_export_entry(kiln::encode_export_entry(e), why);
  ASSERT_TRUE(back) << why;
  ASSERT_EQ(back->geobuffers.size(), e.geobuffers.size());
  // GeoBuffers come back as the same pack chunk bytes.
  for (size_t i = 0; i < e.geobuffers.size(); ++i)
    EXPECT_EQ(kiln::encode_geobuffer(back->geobuffers[i]), kiln::encode_geobuffer(e.geobuffers[i]));
  // The preview mesh writes the same file.
  EXPECT_EQ(back->preview.encoded->materials, e.preview.encoded->materials);
  EXPECT_EQ(back->preview.bounds_max, e.preview.bounds_max);
  EXPECT_GT(back->preview.encoded->bytes.size(), 0u);
  EXPECT_EQ(preview_glb(*back), preview_glb(e));
}

TEST(ExportEntry, RejectsTruncatedBytesAndMismatchedPrimitives) {
  const std::vector<uint8_t> bytes = kiln::encode_export_entry(sample_export());
  std::string why;
  for (size_t n : {size_t(0), size_t(7), size_t(40), bytes.size() / 2, bytes.size() - 1})
    EXPECT_FALSE(kiln::decode_export_entry(std::span(bytes).first(n), why)) << n;
  kiln::ExportEntry e = sample_export();
  auto encoded = std::make_shared<kiln::GltfEncodedMesh>(*e.preview.encoded);
  encoded->materials.push_back(0);  // a slot for a primitive that is not there
  e.preview.encoded = encoded;
  EXPECT_FALSE(kiln::decode_export_entry(kiln::encode_export_entry(e), why));
}

TEST(StoredResults, EntriesRoundTripValueAndLogAndRejectDamage) {
  auto tex = std::make_shared<kiln::Texture>(2, 3);
  tex->rgba[5] = 77;
  const std::vector<uint8_t> bytes = kiln::encode_cached_result({tex, {{"", "note"}, {"p", "x"}}});
  std::string why;
  std::optional<kiln::CachedResult> r = kiln::decode_cached_result(bytes, why);
  ASSERT_TRUE(r) << why;
  EXPECT_EQ(std::get<std::shared_ptr<kiln::Texture>>(r->value)->rgba, tex->rgba);
  ASSERT_EQ(r->log.size(), 2u);
  EXPECT_EQ(r->log[1].param, "p");
  EXPECT_FALSE(kiln::decode_cached_result(std::span(bytes).first(bytes.size() - 3), why));
  EXPECT_FALSE(kiln::decode_cached_result(std::span(bytes).first(5), why));
}

}  // namespace
