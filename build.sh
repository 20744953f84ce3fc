#!/bin/bash
# kiln's one entry point for newcomers and CI:
#   ./build.sh bake   install what baking needs, build kiln alone, bake assets/demo into out/
#   ./build.sh test   install everything, build with sanitizers, run every test and fuzzer
#   ./build.sh build  install everything and build kiln with its tests and benchmarks
set -euo pipefail
cd "$(dirname "$0")"
BUILD_DIR=${BUILD_DIR:-build}
JOBS=${JOBS:-$(nproc)}

deps() { tools/install-deps; }

build() {
  deps
  cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DKILN_BUILD_TESTS=ON
  cmake --build "$BUILD_DIR" -j "$JOBS"
}

# A newcomer's first bake: only the packages and build steps the kiln binary
# needs, no test frameworks, browser or Node.js, so it is ready in minutes.
# `./build.sh build` later adds the tests to the same folder.
build_kiln() {
  tools/install-deps --bake
  cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DKILN_BUILD_TESTS=OFF
  cmake --build "$BUILD_DIR" -j "$JOBS" --target kiln
}

# The test build: clang with AddressSanitizer and UndefinedBehaviorSanitizer on
# everything, plus libFuzzer's coverage hooks, so the whole suite and the
# fuzzers run checked from one build. -O1 keeps it fast enough for CI; the
# benchmarks are measured in the release build, so they are left out here.
CHECK_DIR=${CHECK_DIR:-build-check}
FUZZ_TARGETS="project pack gltf obj tar"

check_build() {
  deps
  CC=clang CXX=clang++ cmake -S . -B "$CHECK_DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    "-DCMAKE_C_FLAGS_RELWITHDEBINFO=-O1 -gline-tables-only" \
    "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -gline-tables-only" \
    -DKILN_BUILD_TESTS=ON -DKILN_BUILD_FUZZ=ON -DKILN_BUILD_BENCH=OFF
  cmake --build "$CHECK_DIR" -j "$JOBS" "$@"
}

# Every sanitizer report ends the process with a failure and a stack trace.
export ASAN_OPTIONS=${ASAN_OPTIONS:-abort_on_error=0:detect_leaks=1:strict_init_order=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}

fuzz() {
  # Each target for FUZZ_SECONDS (30 in every test pass; longer ones with
  # FUZZ_SECONDS=600 ./build.sh fuzz), from its committed seed corpus.
  for target in $FUZZ_TARGETS; do
    mkdir -p "$CHECK_DIR/corpus-$target"
    "$CHECK_DIR/tests/fuzz/fuzz_$target" -max_total_time="${FUZZ_SECONDS:-30}" -timeout=10 \
      -rss_limit_mb=2048 -print_final_stats=1 "$CHECK_DIR/corpus-$target" \
      "tests/fuzz/corpus/$target"
  done
}

case "${1:-}" in
  build) build ;;
  bake)
    build_kiln
    "$BUILD_DIR/kiln" bake assets/demo/demo.kiln.json --root assets -o out
    ;;
  test)
    check_build
    npm ci --prefix tests/tools --no-audit --no-fund --loglevel=error
    ctest --test-dir "$CHECK_DIR" --output-on-failure -j "$JOBS" | tee "$CHECK_DIR/ctest.log"
    fuzz
    # One closing line for the whole run: ctest's tests plus the fuzz runs.
    total=$(sed -n 's/.*tests failed out of \([0-9]*\).*/\1/p' "$CHECK_DIR/ctest.log" | tail -n 1)
    fuzzers=$(echo $FUZZ_TARGETS | wc -w)
    echo "tests: $((total + fuzzers)) passed, 0 failed (AddressSanitizer and UndefinedBehaviorSanitizer)"
    ;;
  fuzz)
    check_build --target $(for t in $FUZZ_TARGETS; do echo "fuzz_$t"; done)
    fuzz
    ;;
  *)
    echo "usage: ./build.sh bake|test|build|fuzz" >&2
    exit 2
    ;;
esac
