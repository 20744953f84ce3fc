// Pack compression levels: the time build_pack takes to encode one chunk at
// each level, and its stored size, against PackLevel::Max measured in the
// same run (docs/pack-performance.md, "Compression levels"):
//
//   build/tests/kiln_bench --benchmark_filter=PackLevel
//
// BM_PackLevel/kind:K/level:L/threads:T encodes one chunk of kind K in a
// pack of its own (build_pack, no cache) at level L (0 fast, 1 default,
// 2 max) on T threads (1, or 4: frames of a split chunk in parallel). Kinds:
// 0 a meshopt_zstd GeoBuffer, 1 a zstd GeoBuffer of float32 data (both the
// static program on an icosphere of 327,680 triangles, mesh.icosphere level
// 7; quantised: unorm16 positions, oct16 normals, float16 UVs; float32:
// position, normal, UV as float32), 2 BC1, 3 BC5, 4 RGBA8 sRGB texture
// chunks (2048 x 2048 texture.perlin, 6 octaves, with mips). Counters:
// `raw_bytes` the chunk, `stored_bytes` what the pack stores, `x_max_bytes`
// = stored / Max's stored bytes (target for default: <= 1.05), `x_max_speed`
// = Max's time on one thread / this time (target for default: >= 10), `MB/s`
// raw bytes encoded per second. Max's time is measured once per kind, on one
// thread, before the first benchmark of that kind.
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "baker/mesh/primitives.h"
#include "formats/pack/pack_chunks.h"
#include "formats/pack/pack_reader.h"
#include "formats/pack/pack_writer.h"
#include "packer/pack_builder.h"
#include "packer/programs.h"
#include "support/op_harness.h"
#include "support/threads.h"

namespace {

using kiln::PackChunkInput;
using kiln::PackLevel;

constexpr const char* kKindNames[] = {"meshopt_zstd GeoBuffer", "zstd float32 GeoBuffer",
                                      "BC1 texture", "BC5 texture", "RGBA8 texture"};
constexpr int kKinds = 5;

PackChunkInput geobuffer_chunk(bool quantised) {
  const kiln::Mesh sphere = kiln::make_icosphere(1.0f, 7);
  kiln::ProgramOptions o;
  if (quantised) {
    o.position = kiln::PositionStorage::unorm16;
    o.normal = kiln::NormalStorage::oct16;
    o.uv = kiln::UvStorage::float16;
  }
  kiln::PackMeshExport e{
      "sphere",
      "static",
      kiln::build_program(sphere, o),
      {nullptr},
      quantised ? kiln::GeoCompression::meshopt_zstd : kiln::GeoCompression::zstd};
  return kiln::assemble_pack("bench", {e}, {}).at(1);
}

PackChunkInput texture_chunk(const char* format) {
  kiln::test::TestInputs none;
  auto noise = std::get<std::shared_ptr<kiln::Texture>>(kiln::test::run_op(
      "texture.perlin", {{"width", 2048}, {"height", 2048}, {"octaves", 6}, {"seed", 3}}, none));
  kiln::test::TestInputs in;
  in.add("in", noise);
  auto tex = std::get<std::shared_ptr<kiln::Texture>>(
      kiln::test::run_op("texture.format", {{"format", format}}, in));
  const std::vector<kiln::PackTextureExport> exports{{"t", tex.get(), kiln::Hash128{1, 2}}};
  return kiln::assemble_pack("bench", {}, exports).at(1);
}

const PackChunkInput& level_chunk(int kind) {
  static std::unique_ptr<PackChunkInput> chunks[kKinds];
  if (!chunks[kind]) {
    static const char* const formats[] = {"bc1", "bc5", "rgba8_srgb"};
    chunks[kind] = std::make_unique<PackChunkInput>(kind < 2 ? geobuffer_chunk(kind == 0)
                                                             : texture_chunk(formats[kind - 2]));
  }
  return *chunks[kind];
}

struct Encoded {
  uint64_t stored = 0;
  double seconds = 0.0;
  std::string codec;
};

Encoded encode(const PackChunkInput& c, PackLevel level, int threads) {
  Encoded e;
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<uint8_t> pack = kiln::test::on_threads(
      threads, [&] { return kiln::build_pack({c}, nullptr, nullptr, level); });
  e.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const kiln::PackReader r{std::span<const uint8_t>(pack)};
  e.stored = r.chunk(0).stored_size;
  e.codec = kiln::codec_name(r.chunk(0).codec);
  return e;
}

const Encoded& max_baseline(int kind) {
  static std::unique_ptr<Encoded> baselines[kKinds];
  if (!baselines[kind])
    baselines[kind] = std::make_unique<Encoded>(encode(level_chunk(kind), PackLevel::Max, 1));
  return *baselines[kind];
}

void BM_PackLevel(benchmark::State& state) {
  const int kind = int(state.range(0));
  const auto level = PackLevel(state.range(1));
  const int threads = int(state.range(2));
  const PackChunkInput& chunk = level_chunk(kind);
  const Encoded& max = max_baseline(kind);
  Encoded e;
  double total = 0.0;
  for (auto _ : state) {
    e = encode(chunk, level, threads);
    state.SetIterationTime(e.seconds);
    total += e.seconds;
  }
  const double mean = total / double(state.iterations());
  state.counters["raw_bytes"] = double(chunk.data.size());
  state.counters["stored_bytes"] = double(e.stored);
  state.counters["x_max_bytes"] = double(e.stored) / double(max.stored);
  state.counters["x_max_speed"] = max.seconds / mean;
  state.counters["MB/s"] = double(chunk.data.size()) / mean / 1e6;
  state.SetLabel(std::string(kKindNames[kind]) + " at " +
                 std::string(kiln::pack_level_name(level)) + ", stored as " + e.codec);
}

void level_args(benchmark::internal::Benchmark* b) {
  b->ArgNames({"kind", "level", "threads"});
  for (int kind = 0; kind < kKinds; ++kind) {
    for (int level : {int(PackLevel::Fast), int(PackLevel::Default), int(PackLevel::Max)})
      b->Args({kind, level, 1});
    for (int level : {int(PackLevel::Fast), int(PackLevel::Default)})
      b->Args({kind, level, kiln::test::kManyThreads});
  }
}
BENCHMARK(BM_PackLevel)
    ->Apply(level_args)
    ->UseManualTime()
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);

}  // namespace
