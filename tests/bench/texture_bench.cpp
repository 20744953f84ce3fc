// Texture benchmarks. Machines are shared and noisy, so every figure that
// matters is reported against a baseline measured in the same run: memcpy of
// the same bytes, and OpenImageIO's separable Gaussian on the same image.
//
//   build/tests/kiln_bench --benchmark_filter=Blur
//
// Counters: `MP/s` megapixels per second; `x_memcpy` the time memcpy (in this
// run) takes to copy the image once per pass the op must make over it, divided
// by the op's time. 1.0 = as fast as the memory-bandwidth bound; for blur (six
// passes: three per axis) the target is 0.25, within 4x of that bound.
#include <algorithm>
#include <chrono>
#include <cstring>
#include <string>
#include <vector>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <benchmark/benchmark.h>

#include "baker/ops/registry.h"
#include "baker/texture/blur.h"
#include "baker/texture/perlin.h"
#include "support/op_harness.h"

namespace {

using kiln::Texture;

double g_memcpy_bytes_per_second = 0.0;

Texture noise_texture(int size) {
  kiln::test::TestInputs none;
  nlohmann::json p{{"width", size}, {"height", size}, {"seed", 3}};
  return *std::get<std::shared_ptr<Texture>>(kiln::test::run_op("texture.perlin", p, none));
}

// memcpy speed over a buffer of `bytes`, best of a few runs, as the bound
// that image passes are compared with.
double measure_memcpy(size_t bytes) {
  std::vector<char> a(bytes, 1), b(bytes, 0);
  double best = 1e30;
  for (int i = 0; i < 20; ++i) {
    auto t0 = std::chrono::steady_clock::now();
    std::memcpy(b.data(), a.data(), bytes);
    benchmark::DoNotOptimize(b.data());
    best = std::min(best,
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return double(bytes) / best;
}

void set_rates(benchmark::State& state, const Texture& t, double traffic_bytes) {
  double px = double(t.width) * t.height;
  state.counters["MP/s"] =
      benchmark::Counter(px * double(state.iterations()) / 1e6, benchmark::Counter::kIsRate);
  state.counters["x_memcpy"] =
      benchmark::Counter(traffic_bytes * double(state.iterations()) / g_memcpy_bytes_per_second,
                         benchmark::Counter::kIsRate);
}

void BM_Memcpy(benchmark::State& state) {
  const size_t bytes = size_t(state.range(0)) * size_t(state.range(0)) * 8;
  std::vector<char> a(bytes, 1), b(bytes);
  for (auto _ : state) {
    std::memcpy(b.data(), a.data(), bytes);
    benchmark::DoNotOptimize(b.data());
  }
  state.SetBytesProcessed(int64_t(bytes) * state.iterations());
}
BENCHMARK(BM_Memcpy)->Arg(1024)->Arg(2048)->UseRealTime();

// Flat cost: the time per pixel must not grow with the radius.
void BM_BlurRadius(benchmark::State& state) {
  const Texture src = noise_texture(1024);
  kiln::BlurParams p;
  p.radius_x = p.radius_y = float(state.range(0));
  p.passes = 3;
  Texture t = src;
  for (auto _ : state) {
    state.PauseTiming();
    std::copy(src.rgba.begin(), src.rgba.end(), t.rgba.begin());  // no fresh pages to fault in
    state.ResumeTiming();
    kiln::blur_texture(t, p);
    benchmark::DoNotOptimize(t.rgba.data());
  }
  // Each of the 3 passes per axis reads and writes the image once.
  set_rates(state, src, 6.0 * double(src.bytes()));
}
BENCHMARK(BM_BlurRadius)->Arg(1)->Arg(2)->Arg(4)->Arg(8)->Arg(16)->Arg(32)->Arg(64)->UseRealTime();

void BM_Blur2048_R16(benchmark::State& state) {
  const Texture src = noise_texture(2048);
  kiln::BlurParams p;
  p.radius_x = p.radius_y = 16.0f;
  p.passes = 3;
  Texture t = src;
  for (auto _ : state) {
    state.PauseTiming();
    std::copy(src.rgba.begin(), src.rgba.end(), t.rgba.begin());  // no fresh pages to fault in
    state.ResumeTiming();
    kiln::blur_texture(t, p);
    benchmark::DoNotOptimize(t.rgba.data());
  }
  set_rates(state, src, 6.0 * double(src.bytes()));
}
BENCHMARK(BM_Blur2048_R16)->UseRealTime()->Unit(benchmark::kMillisecond);

// The same blur strength with OpenImageIO: three box passes of radius 16
// have sigma = sqrt(3 * (33^2 - 1) / 12) ~ 16.5 px; OIIO's "gaussian" of
// width w has sigma w / 6, so w = 99. Separable: a row kernel, then a column.
void BM_OiioGaussian2048_R16(benchmark::State& state) {
  const Texture src = noise_texture(2048);
  OIIO::ImageSpec spec(src.width, src.height, 4, OIIO::TypeDesc::UINT16);
  OIIO::ImageBuf in(spec, const_cast<uint16_t*>(src.rgba.data()));
  OIIO::ImageBuf row = OIIO::ImageBufAlgo::make_kernel("gaussian", 99.0f, 1.0f);
  OIIO::ImageBuf col = OIIO::ImageBufAlgo::make_kernel("gaussian", 1.0f, 99.0f);
  for (auto _ : state) {
    OIIO::ImageBuf h = OIIO::ImageBufAlgo::convolve(in, row);
    OIIO::ImageBuf v = OIIO::ImageBufAlgo::convolve(h, col);
    benchmark::DoNotOptimize(v.localpixels());
  }
  set_rates(state, src, 6.0 * double(src.bytes()));
}
BENCHMARK(BM_OiioGaussian2048_R16)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace

// Every registered texture op at 1024x1024 with its default parameters;
// inputs are a noise texture (import needs a file and is left out).
void register_texture_op_benchmarks() {
  g_memcpy_bytes_per_second = measure_memcpy(size_t(2048) * 2048 * 8);
  for (const kiln::OpSpec* spec : kiln::Registry::global().all()) {
    if (spec->output != kiln::ValueType::texture || spec->name == "texture.import") continue;
    bool texture_inputs = true;
    for (const kiln::InputSpec& in : spec->inputs)
      texture_inputs &= in.type == kiln::ValueType::texture;
    if (!texture_inputs) continue;
    std::string name = "BM_Op/" + spec->name;
    benchmark::RegisterBenchmark(name.c_str(),
                                 [spec](benchmark::State& state) {
                                   const Texture src = noise_texture(1024);
                                   nlohmann::json overrides = nlohmann::json::object();
                                   if (spec->find_param("width")) overrides["width"] = 1024;
                                   if (spec->find_param("height")) overrides["height"] = 1024;
                                   for (auto _ : state) {
                                     state.PauseTiming();
                                     kiln::test::TestInputs inputs;
                                     for (const kiln::InputSpec& in : spec->inputs)
                                       inputs.add(in.name, std::make_shared<Texture>(src));
                                     state.ResumeTiming();
                                     kiln::Value out =
                                         kiln::test::run_op(spec->name, overrides, inputs);
                                     benchmark::DoNotOptimize(out);
                                   }
                                   set_rates(state, src, double(src.bytes()));
                                 })
        ->UseRealTime()
        ->Unit(benchmark::kMillisecond);
  }
}
