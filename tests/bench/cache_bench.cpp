// Value codec benchmarks (the op-result cache's bytes): encode_value and
// decode_value of a 1024x1024 Perlin noise texture (8 MiB of pixels) and of a
// UV sphere of 448 x 224 triangulated to 199,808 triangles with normals, UVs
// and MikkTSpace tangents. As elsewhere, figures that matter are ratios
// against a baseline measured in the same run:
//
//   build/tests/kiln_bench --benchmark_filter=Value
//
// Counters: `MB/s` of uncompressed payload, `x_memcpy` = the time memcpy (best
// of 20 in this run, into a kept buffer) takes to copy the payload once /
// the call's time, `ratio` = encoded / payload bytes.
// BM_ValueZstdLevel/<value>/<level> compresses the payload alone at zstd level
// 1 and 3 and BM_ValueUnzstdLevel decompresses those frames: the figures the
// codec's level was chosen from (kValueZstdLevel).
#include <algorithm>
#include <chrono>
#include <cstring>
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>

#include <zstd.h>
#include "bench/memcpy_baseline.h"

#include "baker/cache/value_codec.h"
#include "baker/mesh/primitives.h"
#include "baker/mesh/tangents.h"
#include "baker/mesh/triangulate.h"
#include "support/op_harness.h"

namespace {

using kiln::Value;

enum Kind { kTexture, kMesh };

const Value& sample(int kind) {
  static const Value texture = [] {
    kiln::test::TestInputs none;
    nlohmann::json p{{"width", 1024}, {"height", 1024}, {"seed", 3}};
    return kiln::test::run_op("texture.perlin", p, none);
  }();
  static const Value mesh = [] {
    auto m = std::make_shared<kiln::Mesh>(kiln::make_sphere(1.0f, 448, 224));
    kiln::triangulate_mesh(*m);
    m->corner_tangent = kiln::mikktspace_tangents(*m);
    return Value(m);
  }();
  return kind == kTexture ? texture : mesh;
}

const char* kind_name(int kind) {
  return kind == kTexture ? "texture 1024x1024" : "mesh 199808 triangles";
}

// The uncompressed payload inside codec bytes.
std::vector<uint8_t> payload_of(const std::vector<uint8_t>& bytes) {
  uint64_t size;
  std::memcpy(&size, bytes.data() + 9, 8);
  std::vector<uint8_t> out(size);
  ZSTD_decompress(out.data(), out.size(), bytes.data() + kiln::kValueHeaderSize,
                  bytes.size() - kiln::kValueHeaderSize);
  return out;
}

using kiln::bench::memcpy_seconds;

void set_counters(benchmark::State& state, size_t payload, size_t encoded) {
  const double iterations = double(state.iterations());
  state.counters["MB/s"] =
      benchmark::Counter(double(payload) * iterations / 1e6, benchmark::Counter::kIsRate);
  state.counters["x_memcpy"] =
      benchmark::Counter(memcpy_seconds(payload) * iterations, benchmark::Counter::kIsRate);
  state.counters["ratio"] = double(encoded) / double(payload);
  state.SetLabel(kind_name(int(state.range(0))));
}

void BM_ValueEncode(benchmark::State& state) {
  const Value& v = sample(int(state.range(0)));
  std::vector<uint8_t> bytes = kiln::encode_value(v);  // warm-up
  for (auto _ : state) {
    bytes = kiln::encode_value(v);
    benchmark::DoNotOptimize(bytes.data());
  }
  set_counters(state, payload_of(bytes).size(), bytes.size());
}
BENCHMARK(BM_ValueEncode)
    ->ArgName("value")
    ->Arg(kTexture)
    ->Arg(kMesh)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_ValueDecode(benchmark::State& state) {
  const std::vector<uint8_t> bytes = kiln::encode_value(sample(int(state.range(0))));
  benchmark::DoNotOptimize(kiln::decode_value(bytes));  // warm-up
  for (auto _ : state) {
    Value v = kiln::decode_value(bytes);
    benchmark::DoNotOptimize(v);
  }
  set_counters(state, payload_of(bytes).size(), bytes.size());
}
BENCHMARK(BM_ValueDecode)
    ->ArgName("value")
    ->Arg(kTexture)
    ->Arg(kMesh)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// ZSTD_compressCCtx of the payload alone into a kept buffer.
void BM_ValueZstdLevel(benchmark::State& state) {
  const std::vector<uint8_t> payload = payload_of(kiln::encode_value(sample(int(state.range(0)))));
  const int level = int(state.range(1));
  std::vector<uint8_t> out(ZSTD_compressBound(payload.size()));
  ZSTD_CCtx* cctx = ZSTD_createCCtx();
  size_t n = ZSTD_compressCCtx(cctx, out.data(), out.size(), payload.data(), payload.size(), level);
  for (auto _ : state) {
    n = ZSTD_compressCCtx(cctx, out.data(), out.size(), payload.data(), payload.size(), level);
    benchmark::DoNotOptimize(out.data());
  }
  ZSTD_freeCCtx(cctx);
  set_counters(state, payload.size(), n);
}
BENCHMARK(BM_ValueZstdLevel)
    ->ArgNames({"value", "level"})
    ->ArgsProduct({{kTexture, kMesh}, {1, 3}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// ZSTD_decompressDCtx of the payload's frame at the level into a kept buffer.
void BM_ValueUnzstdLevel(benchmark::State& state) {
  const std::vector<uint8_t> payload = payload_of(kiln::encode_value(sample(int(state.range(0)))));
  const int level = int(state.range(1));
  std::vector<uint8_t> frame(ZSTD_compressBound(payload.size()));
  frame.resize(ZSTD_compress(frame.data(), frame.size(), payload.data(), payload.size(), level));
  std::vector<uint8_t> out(payload.size());
  ZSTD_DCtx* dctx = ZSTD_createDCtx();
  ZSTD_decompressDCtx(dctx, out.data(), out.size(), frame.data(), frame.size());
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        ZSTD_decompressDCtx(dctx, out.data(), out.size(), frame.data(), frame.size()));
    benchmark::DoNotOptimize(out.data());
  }
  ZSTD_freeDCtx(dctx);
  set_counters(state, payload.size(), frame.size());
}
BENCHMARK(BM_ValueUnzstdLevel)
    ->ArgNames({"value", "level"})
    ->ArgsProduct({{kTexture, kMesh}, {1, 3}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
