include(GoogleTest)

# Unit tests: one *_test.cpp per concern, each its own binary `<name>_test`
# and one ctest test that runs all of it. A process per GoogleTest would
# spend most of its time loading the ~270 shared libraries OpenImageIO pulls
# in (twice as long under the sanitizers) rather than testing.
file(GLOB KILN_UNIT_TEST_SOURCES CONFIGURE_DEPENDS unit/*_test.cpp)
foreach(src ${KILN_UNIT_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE kiln_serve kiln_engine GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    KILN_SOURCE_DIR="${PROJECT_SOURCE_DIR}" KILN_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
  add_test(NAME ${name} COMMAND ${name})
endforeach()

# The set of files `kiln watch` watches is computed beside the command.
target_sources(watched_files_test PRIVATE ${PROJECT_SOURCE_DIR}/baker/cli/watch.cpp
  ${PROJECT_SOURCE_DIR}/baker/cli/input_options.cpp
  ${PROJECT_SOURCE_DIR}/baker/cli/pack_level_option.cpp
  ${PROJECT_SOURCE_DIR}/baker/cli/stop_signals.cpp)
target_link_libraries(watched_files_test PRIVATE CLI11::CLI11)

# Benchmarks are built, not run by ctest: `build/tests/kiln_bench`.
file(GLOB KILN_BENCH_SOURCES CONFIGURE_DEPENDS bench/*.cpp)
if(KILN_BENCH_SOURCES AND KILN_BUILD_BENCH)
  add_executable(kiln_bench ${KILN_BENCH_SOURCES})
  target_link_libraries(kiln_bench PRIVATE kiln_engine benchmark::benchmark GTest::gtest)
  # The mesh benchmarks measure against OpenMesh; nothing else links it.
  target_link_libraries(kiln_bench PRIVATE OpenMeshCore)
  target_include_directories(kiln_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  # The incremental-bake benchmarks bake the sample projects.
  target_compile_definitions(kiln_bench PRIVATE KILN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# glTF validation: write_sample_glb writes the sample documents through the
# glTF writer, as GLB (plain, Draco, quantised, both) and as .gltf, and the
# Khronos glTF validator (tests/tools/validate-gltf.mjs) must report neither an
# error nor a warning on any of them. Needs node at configure time and
# `npm ci --prefix tests/tools` before running (./build.sh test does both).
add_executable(write_sample_glb tools/write_sample_glb.cpp)
target_link_libraries(write_sample_glb PRIVATE kiln_gltf kiln_image)
find_program(KILN_NODE_EXECUTABLE node)
set(KILN_VALIDATE_GLTF ${CMAKE_CURRENT_SOURCE_DIR}/tools/validate-gltf.mjs)
if(KILN_NODE_EXECUTABLE)
  set(KILN_GLTF_SAMPLES ${CMAKE_CURRENT_BINARY_DIR}/gltf_samples)
  add_test(NAME gltf_sample_write COMMAND write_sample_glb ${KILN_GLTF_SAMPLES})
  set_tests_properties(gltf_sample_write PROPERTIES FIXTURES_SETUP gltf_samples)
  set(KILN_GLTF_SAMPLE_FILES)
  foreach(stem cube mixed features empty)
    foreach(variant .glb -draco.glb -quantized.glb -draco-quantized.glb .gltf)
      list(APPEND KILN_GLTF_SAMPLE_FILES ${KILN_GLTF_SAMPLES}/${stem}${variant})
    endforeach()
  endforeach()
  add_test(NAME gltf_validator_sample
    COMMAND ${KILN_NODE_EXECUTABLE} ${KILN_VALIDATE_GLTF} --no-warnings ${KILN_GLTF_SAMPLE_FILES})
  # Fails (exit 3, with the command to run) when the validator package is not
  # installed: a preview nobody validated is not a passing test.
  set_tests_properties(gltf_validator_sample PROPERTIES FIXTURES_REQUIRED gltf_samples TIMEOUT 120)
else()
  message(FATAL_ERROR "kiln tests need Node.js for the Khronos glTF validator: apt-get install nodejs npm "
    "(or configure with -DKILN_BUILD_TESTS=OFF)")
endif()

# mesh_tangents_test compares with the reference MikkTSpace (npm `mikktspace`)
# through node; map_bake_test decodes baked normal maps with its tangents.
foreach(test mesh_tangents_test map_bake_test)
  target_compile_definitions(${test} PRIVATE KILN_NODE="${KILN_NODE_EXECUTABLE}"
    KILN_MIKKTSPACE_REFERENCE="${CMAKE_CURRENT_SOURCE_DIR}/tools/mikktspace-reference.mjs")
endforeach()

# The pack benchmarks compare sizes with gltfpack (npm `gltfpack`) through node.
if(TARGET kiln_bench)
  target_compile_definitions(kiln_bench PRIVATE KILN_NODE="${KILN_NODE_EXECUTABLE}"
    KILN_GLTFPACK="${CMAKE_CURRENT_SOURCE_DIR}/tools/node_modules/gltfpack/cli.js")
endif()

# End-to-end tests run the real `kiln` binary.
file(GLOB KILN_E2E_TEST_SOURCES CONFIGURE_DEPENDS e2e/*_test.cpp)
if(KILN_E2E_TEST_SOURCES)
add_executable(kiln_e2e_tests ${KILN_E2E_TEST_SOURCES})
target_link_libraries(kiln_e2e_tests PRIVATE kiln_serve kiln_engine GTest::gtest GTest::gtest_main)
target_include_directories(kiln_e2e_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
add_dependencies(kiln_e2e_tests kiln)
target_compile_definitions(kiln_e2e_tests PRIVATE
  KILN_SOURCE_DIR="${PROJECT_SOURCE_DIR}" KILN_BINARY="$<TARGET_FILE:kiln>"
  KILN_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
  KILN_NODE="${KILN_NODE_EXECUTABLE}" KILN_VALIDATE_GLTF="${KILN_VALIDATE_GLTF}"
  KILN_VALIDATE_SCHEMA="${CMAKE_CURRENT_SOURCE_DIR}/tools/validate-schema.mjs")
gtest_discover_tests(kiln_e2e_tests DISCOVERY_TIMEOUT 120)
endif()

# `kiln serve` answers as its OpenAPI description says: the description is
# valid OpenAPI 3, and a real server's answers to requests reaching every
# route have described statuses and bodies matching their schemas.
add_test(NAME serve_openapi COMMAND ${KILN_NODE_EXECUTABLE}
  ${CMAKE_CURRENT_SOURCE_DIR}/tools/check-openapi.mjs $<TARGET_FILE:kiln>
  ${PROJECT_SOURCE_DIR}/baker/serve/openapi.json)
set_tests_properties(serve_openapi PROPERTIES TIMEOUT 300)


# Previews of every sample project (assets/lib is an include library) as users
# get them: previews/<variant>/<project>/ holds one bake and its report.json.
# plain also writes .gltf files; draco and quantized use the preview options.
# The variants share one result cache (emptied with the previews), so the
# later ones load the op results the first computed, several bakes at once.
# The validator and browser tests read them (fixture `previews`).
file(GLOB KILN_SAMPLE_PROJECTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/assets/*/*.kiln.json)
list(FILTER KILN_SAMPLE_PROJECTS EXCLUDE REGEX "/assets/lib/")
set(KILN_PREVIEWS ${CMAKE_CURRENT_BINARY_DIR}/previews)
add_test(NAME previews_clean COMMAND ${CMAKE_COMMAND} -E rm -rf ${KILN_PREVIEWS})
set_tests_properties(previews_clean PROPERTIES FIXTURES_SETUP previews_clean)
foreach(variant plain draco quantized)
  if(variant STREQUAL "plain")
    set(flags --gltf)
  elseif(variant STREQUAL "draco")
    set(flags --preview-draco)
  else()
    set(flags --preview-quantize)
  endif()
  foreach(project ${KILN_SAMPLE_PROJECTS})
    get_filename_component(name ${project} NAME)
    string(REPLACE ".kiln.json" "" name ${name})
    set(dir ${KILN_PREVIEWS}/${variant}/${name})
    add_test(NAME previews_bake_${variant}_${name}
      COMMAND $<TARGET_FILE:kiln> bake ${project} --root ${PROJECT_SOURCE_DIR}/assets -q -o ${dir}
        --report ${dir}/report.json ${flags}
        --cache-dir ${KILN_PREVIEWS}/cache)
    set_tests_properties(previews_bake_${variant}_${name} PROPERTIES
      FIXTURES_SETUP previews FIXTURES_REQUIRED previews_clean)
  endforeach()
endforeach()
# Every preview of every variant: no error and no warning from the Khronos validator.
add_test(NAME gltf_validator_previews
  COMMAND ${KILN_NODE_EXECUTABLE} ${KILN_VALIDATE_GLTF} --no-warnings ${KILN_PREVIEWS})
set_tests_properties(gltf_validator_previews PROPERTIES FIXTURES_REQUIRED previews TIMEOUT 300)

# Tangent handedness in every preview of every variant and every pack: at each
# corner of each triangle with a tangent, cross(N, T.xyz) * T.w points where
# the triangle's v decreases (glTF's UV origin is the image's top left).
# Previews are read with tinygltf and Draco's decoder rather than kiln's glTF
# code; tangent_frames_test shows the checker catches flipped frames in each
# form it reads.
add_library(kiln_tangent_frames STATIC tools/tangent_frames.cpp)
target_include_directories(kiln_tangent_frames PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kiln_tangent_frames PUBLIC glm::glm
  PRIVATE kiln_pack TinyGLTF::TinyGLTF draco::draco)
add_executable(check_tangent_frames tools/check_tangent_frames.cpp)
target_link_libraries(check_tangent_frames PRIVATE kiln_tangent_frames)
target_link_libraries(tangent_frames_test PRIVATE kiln_tangent_frames)
add_test(NAME tangent_frames_previews COMMAND check_tangent_frames
  ${KILN_PREVIEWS}/plain ${KILN_PREVIEWS}/draco ${KILN_PREVIEWS}/quantized)
set_tests_properties(tangent_frames_previews PROPERTIES FIXTURES_REQUIRED previews TIMEOUT 300)

# A missing dependency stops the configure step naming the Debian package.
add_test(NAME cmake_names_missing_debian_package
  COMMAND ${CMAKE_COMMAND} -S ${PROJECT_SOURCE_DIR} -B ${CMAKE_CURRENT_BINARY_DIR}/missing-dep-config
    -G ${CMAKE_GENERATOR} -DKILN_BUILD_TESTS=OFF -DCMAKE_DISABLE_FIND_PACKAGE_zstd=ON)
set_tests_properties(cmake_names_missing_debian_package PROPERTIES
  PASS_REGULAR_EXPRESSION "zstd not found\\.[ \n]+Install the Debian package: apt-get install[ \n]+libzstd-dev")

# Browser tests: headless Chromium (Debian's, through playwright-core) renders
# every glTF preview that the `previews` fixture bakes, in each variant, and
# checks it loads, draws and has the reported bounds, that the plain .glb
# ones are lit on the side facing the light and show their base colour
# textures' colours, and that the variants of an export look the same; then
# drives `kiln view` on a plain and a Draco folder of them. Pictures and
# screenshots are left in previews-rendered/. The browser scripts exit 3
# naming what to install when Chromium, playwright-core (tests/tools) or three
# (baker/cli/viewer) is missing. The fixture's folders are found when the test
# runs.
set(KILN_PREVIEWS ${CMAKE_CURRENT_BINARY_DIR}/previews)
set(KILN_PREVIEWS_RENDERED ${CMAKE_CURRENT_BINARY_DIR}/previews-rendered)
add_test(NAME browser_render_previews
  COMMAND ${KILN_NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tools/render-gltf.mjs
    --reports-dir ${KILN_PREVIEWS} --out ${KILN_PREVIEWS_RENDERED})
add_test(NAME browser_kiln_view
  COMMAND ${KILN_NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tools/view-test.mjs
    --kiln $<TARGET_FILE:kiln>
    --dir ${KILN_PREVIEWS}/plain/meshes --dir ${KILN_PREVIEWS}/draco/meshes
    --out ${KILN_PREVIEWS_RENDERED}/kiln-view)
set_tests_properties(browser_render_previews browser_kiln_view PROPERTIES
  FIXTURES_REQUIRED previews TIMEOUT 300 RUN_SERIAL TRUE)

# Normal maps light the right way: kiln bakes a quad whose normal map (its own
# texture.normals) is one horizontal ridge, with tangents (fixture
# `normal_map_lighting`, no cache so every run bakes); three.js must show the
# ridge's upper slope brighter under a light from above, and the same picture
# when the TANGENT attribute is dropped and it derives the frame itself.
set(KILN_NORMAL_MAP_LIGHTING ${CMAKE_CURRENT_BINARY_DIR}/normal-map-lighting)
add_test(NAME normal_map_lighting_bake
  COMMAND $<TARGET_FILE:kiln> bake ${CMAKE_CURRENT_SOURCE_DIR}/data/projects/normal-map-lighting.kiln.json
    -q -o ${KILN_NORMAL_MAP_LIGHTING} --report ${KILN_NORMAL_MAP_LIGHTING}/report.json --no-cache)
set_tests_properties(normal_map_lighting_bake PROPERTIES FIXTURES_SETUP normal_map_lighting)
add_test(NAME browser_normal_map_lighting
  COMMAND ${KILN_NODE_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tools/normal-map-lighting.mjs
    --report ${KILN_NORMAL_MAP_LIGHTING}/report.json --out ${KILN_PREVIEWS_RENDERED}/normal-map-lighting)
set_tests_properties(browser_normal_map_lighting PROPERTIES
  FIXTURES_REQUIRED normal_map_lighting TIMEOUT 120 RUN_SERIAL TRUE)
