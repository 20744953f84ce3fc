#!/bin/bash
# kiln's one entry point for newcomers and CI:
#   ./build.sh bake   install what is missing, build, bake assets/demo into out/
#   ./build.sh test   install what is missing, build, run every test
#   ./build.sh build  install what is missing and build only
set -euo pipefail
cd "$(dirname "$0")"
BUILD_DIR=${BUILD_DIR:-build}
JOBS=${JOBS:-$(nproc)}

deps() { tools/install-deps; }

build() {
  deps
  cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release
  cmake --build "$BUILD_DIR" -j "$JOBS"
}

fuzz() {
  # The project-parser and pack-reader fuzzers need clang's libFuzzer; a short
  # run of each in every test pass, longer ones with FUZZ_SECONDS=600 ./build.sh fuzz.
  CC=clang CXX=clang++ cmake -S . -B "$BUILD_DIR-fuzz" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DKILN_BUILD_TESTS=OFF -DKILN_BUILD_FUZZ=ON
  cmake --build "$BUILD_DIR-fuzz" -j "$JOBS" --target fuzz_project fuzz_pack
  for target in project pack; do
    mkdir -p "$BUILD_DIR-fuzz/corpus-$target"
    "$BUILD_DIR-fuzz/tests/fuzz/fuzz_$target" -max_total_time="${FUZZ_SECONDS:-30}" -timeout=10 \
      -rss_limit_mb=2048 -print_final_stats=1 "$BUILD_DIR-fuzz/corpus-$target" \
      "tests/fuzz/corpus/$target"
  done
}

case "${1:-}" in
  build) build ;;
  bake)
    build
    "$BUILD_DIR/kiln" bake assets/demo/demo.kiln.json --root assets -o out
    ;;
  test)
    build
    npm ci --prefix tests/tools --no-audit --no-fund --loglevel=error
    ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS" | tee "$BUILD_DIR/ctest.log"
    fuzz
    # One closing line for the whole run: ctest's tests plus the two fuzz runs.
    total=$(sed -n 's/.*tests failed out of \([0-9]*\).*/\1/p' "$BUILD_DIR/ctest.log" | tail -n 1)
    echo "tests: $((total + 2)) passed, 0 failed"
    ;;
  fuzz) deps; fuzz ;;
  *)
    echo "usage: ./build.sh bake|test|build|fuzz" >&2
    exit 2
    ;;
esac
