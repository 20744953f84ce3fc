// PNG encoding: kiln's encoder (formats/image/png.cpp, libdeflate) against
// the OpenImageIO writer it replaced (libpng, zlib level 6), both timed in the
// same run on the same 2048x2048 RGBA textures, plus memcpy of the 8-bit
// image as the memory-bound floor.
//
//   build/tests/kiln_bench --benchmark_filter=PngEncode
//
// Counters: `speedup` OIIO's time / kiln's; `size_ratio` kiln's bytes /
// OIIO's; `x_memcpy` memcpy's time for the 16 MiB of 8-bit pixels / kiln's
// time; `kiln_ms`, `oiio_ms` the best time of each; `kiln_KiB`, `oiio_KiB`.
#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <benchmark/benchmark.h>

#include "formats/image/png.h"
#include "memcpy_baseline.h"
#include "support/op_harness.h"

namespace {

using kiln::Texture;

// The encoder kiln used up to "kiln png 1": OpenImageIO's PNG writer with a
// fresh spec (no metadata), from 8-bit values rounded by kiln.
std::vector<uint8_t> oiio_encode_png_rgba8(const uint16_t* rgba16, int width, int height) {
  const size_t count = size_t(width) * size_t(height) * 4;
  std::vector<uint8_t> rgba8(count);
  for (size_t i = 0; i < count; ++i)
    rgba8[i] = uint8_t((uint32_t(rgba16[i]) * 255u + 32767u) / 65535u);
  std::vector<unsigned char> out;
  OIIO::Filesystem::IOVecOutput proxy(out);
  auto writer = OIIO::ImageOutput::create("png", &proxy);
  OIIO::ImageSpec spec(width, height, 4, OIIO::TypeDesc::UINT8);
  spec.attribute("oiio:UnassociatedAlpha", 1);
  OIIO::Filesystem::IOProxy* proxy_ptr = &proxy;
  spec.attribute("oiio:ioproxy", OIIO::TypeDesc::PTR, &proxy_ptr);
  writer->open("memory.png", spec);
  writer->write_image(OIIO::TypeDesc::UINT8, rgba8.data());
  writer->close();
  return std::vector<uint8_t>(out.begin(), out.end());
}

Texture make(const char* op, const nlohmann::json& params) {
  kiln::test::TestInputs none;
  return *std::get<std::shared_ptr<Texture>>(kiln::test::run_op(op, params, none));
}

// Content that compresses badly (fine noise) and well (bricks: flat areas,
// edges), as kiln's textures range between.
const Texture& image(int which) {
  static const Texture noise =
      make("texture.perlin", {{"width", 2048}, {"height", 2048}, {"seed", 3}, {"octaves", 6}});
  static const Texture bricks =
      make("texture.bricks", {{"width", 2048}, {"height", 2048}, {"seed", 2}});
  return which == 0 ? noise : bricks;
}

double seconds(const auto& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void BM_PngEncode2048(benchmark::State& state) {
  const Texture& t = image(int(state.range(0)));
  state.SetLabel(state.range(0) == 0 ? "perlin noise" : "bricks");
  size_t kiln_bytes = 0, oiio_bytes = 0;
  // Untimed first runs of both: pages faulted in, OIIO's plugin loaded.
  kiln_bytes = kiln::encode_png_rgba8(t.rgba.data(), t.width, t.height).size();
  oiio_bytes = oiio_encode_png_rgba8(t.rgba.data(), t.width, t.height).size();
  double kiln_best = 1e30, oiio_best = 1e30;
  for (auto _ : state) {
    kiln_best = std::min(kiln_best, seconds([&] {
      benchmark::DoNotOptimize(kiln::encode_png_rgba8(t.rgba.data(), t.width, t.height));
    }));
    state.PauseTiming();
    oiio_best = std::min(oiio_best, seconds([&] {
      benchmark::DoNotOptimize(oiio_encode_png_rgba8(t.rgba.data(), t.width, t.height));
    }));
    state.ResumeTiming();
  }
  const double memcpy_s = kiln::bench::memcpy_seconds(size_t(t.width) * t.height * 4);
  state.counters["kiln_ms"] = kiln_best * 1e3;
  state.counters["oiio_ms"] = oiio_best * 1e3;
  state.counters["speedup"] = oiio_best / kiln_best;
  state.counters["x_memcpy"] = memcpy_s / kiln_best;
  state.counters["kiln_KiB"] = double(kiln_bytes) / 1024.0;
  state.counters["oiio_KiB"] = double(oiio_bytes) / 1024.0;
  state.counters["size_ratio"] = double(kiln_bytes) / double(oiio_bytes);
}
BENCHMARK(BM_PngEncode2048)->Arg(0)->Arg(1)->Iterations(5)->Unit(benchmark::kMillisecond);

}  // namespace
