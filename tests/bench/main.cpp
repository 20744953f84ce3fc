// kiln_bench's entry point: Google Benchmark plus the texture op benchmarks
// registered at run time.
//
// Memory stays as the C library hands it out, as in the kiln binary. On the
// shared virtual machines a first touch of a 4 KiB page costs around 12 us and
// varies tenfold between runs, so each comparison runs both sides once untimed
// first and compares best or mean times of the runs after.
#include <benchmark/benchmark.h>

void register_texture_op_benchmarks();  // texture_bench.cpp

int main(int argc, char** argv) {
  register_texture_op_benchmarks();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
