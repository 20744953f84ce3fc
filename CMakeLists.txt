cmake_minimum_required(VERSION 3.20)
project(kiln VERSION 0.2.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(KILN_BUILD_TESTS "Build unit and end-to-end tests and benchmarks" ON)
option(KILN_BUILD_BENCH "Build the benchmarks (tests/bench, with KILN_BUILD_TESTS)" ON)
option(KILN_SANITIZE "Check everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(KILN_BUILD_FUZZ "Build libFuzzer targets (needs clang; implies KILN_SANITIZE)" OFF)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(KilnDependencies)
# Debian's libdraco also exports the copy of tinygltf it bundles, a different
# build of the same functions. Every binary names libtinygltf first (a link
# option, ahead of all libraries), so that kiln's glTF code binds to it and
# never to Draco's copy, which crashes on kiln's models; only Draco's own glTF
# code, which kiln never calls, could see the swap.
add_link_options("LINKER:--no-as-needed" "$<TARGET_FILE:TinyGLTF::TinyGLTF>")

add_compile_options(-Wall -Wextra)
# kiln never reads errno after a math call; without this every sqrt carries a
# guarded libm call and no loop with one vectorises. Results are unchanged
# (sqrt is exact either way).
add_compile_options(-fno-math-errno)

if(KILN_SANITIZE OR KILN_BUILD_FUZZ)
  # Any report is fatal, so a test that triggers one fails.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(KILN_BUILD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "KILN_BUILD_FUZZ needs clang: CC=clang CXX=clang++ cmake ...")
  endif()
  # Everything is instrumented for coverage; only the fuzz targets link
  # libFuzzer's main, so the tests of the same build run as usual.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# formats/: file formats, no knowledge of the graph.
# baker/: graph engine, operators, generators, CLI.
# packer/: GeoBuffer programs and pack assembly.
add_subdirectory(formats)
add_subdirectory(baker)
add_subdirectory(packer)
add_subdirectory(baker/serve)
add_subdirectory(baker/cli)

if(KILN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(KILN_BUILD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
