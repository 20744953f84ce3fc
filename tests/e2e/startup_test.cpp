// End-to-end: the kiln binary starts without OpenImageIO. OIIO and the ~260
// libraries it pulls in cost ~0.2 s of loading at every start, so kiln keeps
// its uses in the module libkiln_oiio.so and dlopen()s it the first time an op
// needs it (baker/texture/oiio_module.h). These tests read which shared
// objects the dynamic loader opens (LD_DEBUG=files, written to a file) for
// runs that must not load it and for runs that must.
#include <filesystem>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include "baker/texture/import.h"
#include "support/run_kiln.h"
#include "support/temp_dir.h"

namespace {

namespace fs = std::filesystem;
using kiln::test::quote;
using kiln::test::RunResult;

struct Traced {
  RunResult run;
  std::string loaded;  // the loader's LD_DEBUG=files log of the run
};

// Runs `binary` with `args` under LD_DEBUG=files, the log going to files of
// its own (LD_DEBUG_OUTPUT) rather than into the run's stderr.
Traced run_traced(const fs::path& binary, const std::vector<std::string>& args) {
  static kiln::test::TempDir logs;
  static int n = 0;
  const fs::path dir = logs.path() / std::to_string(n++);
  fs::create_directories(dir);
  std::string cmd = "XDG_CACHE_HOME=";
  cmd += quote((dir / "cache").string());
  cmd += " LD_DEBUG=files LD_DEBUG_OUTPUT=";
  cmd += quote((dir / "ld").string());
  cmd += " ";
  cmd += quote(binary.string());
  for (const std::string& a : args) {
    cmd += ' ';
    cmd += quote(a);
  }
  Traced t;
  t.run = kiln::test::run_command(cmd);
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().rfind("ld.", 0) == 0) t.loaded += kiln::test::slurp(e.path());
  return t;
}

bool loads(const Traced& t, const std::string& lib) {
  return t.loaded.find("file=" + lib) != std::string::npos ||
         t.loaded.find("/" + lib) != std::string::npos;
}

TEST(Startup, VersionLoadsNoOpenImageIO) {
  Traced t = run_traced(KILN_BINARY, {"--version"});
  ASSERT_EQ(t.run.code, 0) << t.run.err;
  ASSERT_NE(t.loaded.find("libc.so.6"), std::string::npos) << "no loader log:\n" << t.loaded;
  EXPECT_FALSE(loads(t, "libOpenImageIO")) << t.loaded;
  EXPECT_FALSE(loads(t, "libkiln_oiio.so")) << t.loaded;
}

TEST(Startup, CheckOfTheDemoLoadsNoOpenImageIO) {
  Traced t = run_traced(KILN_BINARY, {"check", kiln::test::kSamples + "/demo/demo.kiln.json",
                                      "--root", kiln::test::kSamples});
  ASSERT_EQ(t.run.code, 0) << t.run.err;
  EXPECT_FALSE(loads(t, "libOpenImageIO")) << t.loaded;
  EXPECT_FALSE(loads(t, "libkiln_oiio.so")) << t.loaded;
}

TEST(Startup, BakingTheDemoLoadsNoOpenImageIO) {
  kiln::test::TempDir dir;
  Traced t = run_traced(KILN_BINARY, {"bake", kiln::test::kSamples + "/demo/demo.kiln.json",
                                      "--root", kiln::test::kSamples, "-q", "-o",
                                      (dir.path() / "out").string()});
  ASSERT_EQ(t.run.code, 0) << t.run.err;
  EXPECT_TRUE(fs::exists(dir.path() / "out" / "demo.kpack"));
  EXPECT_FALSE(loads(t, "libOpenImageIO")) << t.loaded;
}

// texture.import of a TIFF and texture.text go through the module: the real
// kiln loads it, and the pixels are those OpenImageIO reads (linked into this
// test directly).
TEST(Startup, OpsThatNeedOpenImageIOLoadTheModule) {
  kiln::test::TempDir dir;
  const int w = 4, h = 3;
  std::vector<uint16_t> px(size_t(w) * h * 4);
  for (size_t i = 0; i < px.size(); ++i) px[i] = uint16_t((i * 4099 + 17) & 0xffff);
  {
    auto out = OIIO::ImageOutput::create((dir.path() / "photo.tif").string());
    ASSERT_TRUE(out) << OIIO::geterror();
    OIIO::ImageSpec spec(w, h, 4, OIIO::TypeDesc::UINT16);
    spec.attribute("oiio:UnassociatedAlpha", 1);
    ASSERT_TRUE(out->open((dir.path() / "photo.tif").string(), spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT16, px.data()));
    out->close();
  }
  const fs::path project = dir.write("p.kiln.json", R"({"kiln": 1, "name": "p",
      "ops": [{"id": "photo", "op": "texture.import", "params": {"file": "photo.tif"}},
              {"id": "label", "op": "texture.text", "params": {"width": 64, "height": 32,
                                                                "text": "kiln", "size": 20}}],
      "exports": [{"name": "photo", "texture": "photo"}, {"name": "label", "texture": "label"}]})");
  const fs::path out = dir.path() / "out";
  Traced t = run_traced(KILN_BINARY, {"bake", project.string(), "-q", "-o", out.string()});
  ASSERT_EQ(t.run.code, 0) << t.run.err;
  EXPECT_TRUE(loads(t, "libkiln_oiio.so")) << t.loaded;
  EXPECT_TRUE(loads(t, "libOpenImageIO")) << t.loaded;

  const kiln::Texture got = kiln::import_image(out / "photo.png");
  ASSERT_EQ(got.width, w);
  ASSERT_EQ(got.height, h);
  for (size_t i = 0; i < px.size(); ++i)
    ASSERT_EQ(got.rgba[i], ((uint32_t(px[i]) * 255 + 32767) / 65535) * 257) << "value " << i;
  const kiln::Texture label = kiln::import_image(out / "label.png");
  ASSERT_EQ(label.width, 64);
  bool drawn = false;  // white glyphs over the black background
  for (size_t i = 0; i < label.rgba.size(); i += 4) drawn |= label.rgba[i] > 60000;
  EXPECT_TRUE(drawn);
}

// Without the module kiln still starts and bakes what does not need it; an op
// that does fails naming the file it looked for.
TEST(Startup, AMissingModuleIsNamedByTheOpThatNeedsIt) {
  kiln::test::TempDir dir;
  const fs::path lone = dir.path() / "bin" / "kiln";
  fs::create_directories(lone.parent_path());
  fs::copy_file(KILN_BINARY, lone);
  fs::permissions(lone, fs::perms::owner_all);
  RunResult v = kiln::test::run_command(quote(lone.string()) + " --version");
  EXPECT_EQ(v.code, 0) << v.err;

  const fs::path noise = dir.write("noise.kiln.json", R"({"kiln": 1, "name": "noise",
      "ops": [{"id": "n", "op": "texture.perlin", "params": {"width": 8, "height": 8}}],
      "exports": [{"name": "n", "texture": "n"}]})");
  RunResult ok = kiln::test::run_command(quote(lone.string()) + " bake " + quote(noise.string()) +
                                         " --no-cache -q -o " + quote((dir.path() / "a").string()));
  EXPECT_EQ(ok.code, 0) << ok.err;
  EXPECT_TRUE(fs::exists(dir.path() / "a" / "n.png"));

  const fs::path text = dir.write("text.kiln.json", R"({"kiln": 1, "name": "text",
      "ops": [{"id": "t", "op": "texture.text", "params": {"width": 8, "height": 8}}],
      "exports": [{"name": "t", "texture": "t"}]})");
  RunResult r = kiln::test::run_command(quote(lone.string()) + " bake " + quote(text.string()) +
                                        " --no-cache -q -o " + quote((dir.path() / "b").string()));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("op 't'"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("texture.text failed: kiln loads its OpenImageIO module libkiln_oiio.so "
                       "on first use"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find((lone.parent_path() / "libkiln_oiio.so").string() + ": no such file"),
            std::string::npos)
      << r.err;
}

}  // namespace
