include(GoogleTest)

# Unit tests: one *_test.cpp per concern, each its own binary `test_<name>`,
# discovered by ctest.
file(GLOB KILN_UNIT_TEST_SOURCES CONFIGURE_DEPENDS unit/*_test.cpp)
foreach(src ${KILN_UNIT_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE kiln_bake GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    KILN_SOURCE_DIR="${PROJECT_SOURCE_DIR}" KILN_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endforeach()

# End-to-end tests run the real `kiln` binary.
file(GLOB KILN_E2E_TEST_SOURCES CONFIGURE_DEPENDS e2e/*_test.cpp)
if(KILN_E2E_TEST_SOURCES)
add_executable(kiln_e2e_tests ${KILN_E2E_TEST_SOURCES})
target_link_libraries(kiln_e2e_tests PRIVATE kiln_bake GTest::gtest GTest::gtest_main)
add_dependencies(kiln_e2e_tests kiln)
target_compile_definitions(kiln_e2e_tests PRIVATE
  KILN_SOURCE_DIR="${PROJECT_SOURCE_DIR}" KILN_BINARY="$<TARGET_FILE:kiln>"
  KILN_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
gtest_discover_tests(kiln_e2e_tests DISCOVERY_TIMEOUT 120)
endif()

# Benchmarks are built, not run by ctest: `build/tests/kiln_bench`.
file(GLOB KILN_BENCH_SOURCES CONFIGURE_DEPENDS bench/*_bench.cpp)
if(KILN_BENCH_SOURCES)
  add_executable(kiln_bench ${KILN_BENCH_SOURCES})
  target_link_libraries(kiln_bench PRIVATE kiln_bake benchmark::benchmark benchmark::benchmark_main)
endif()
