# The core: value types, generators, registry and graph engine.
file(GLOB KILN_CORE_SOURCES CONFIGURE_DEPENDS
  graph/*.cpp texture/*.cpp mesh/*.cpp material/*.cpp ops/registry.cpp ops/op_context.cpp)
add_library(kiln_core STATIC ${KILN_CORE_SOURCES})
target_include_directories(kiln_core PUBLIC ${PROJECT_SOURCE_DIR} ${XXHASH_INCLUDE_DIR})
target_link_libraries(kiln_core PUBLIC kiln_project_format glm::glm TBB::tbb fmt::fmt
  nlohmann_json::nlohmann_json)

# Operators register themselves at static-initialisation time, so they are an
# OBJECT library: every object file is linked, none is dropped as unreferenced.
file(GLOB KILN_OP_SOURCES CONFIGURE_DEPENDS ops/texture_*.cpp ops/mesh_*.cpp ops/material*.cpp
  ops/bake_*.cpp)
add_library(kiln_ops OBJECT ${KILN_OP_SOURCES})
target_link_libraries(kiln_ops PUBLIC kiln_core kiln_image)

# The bake pipeline: project -> graph -> ops -> packer -> writers.
file(GLOB KILN_BAKE_SOURCES CONFIGURE_DEPENDS bake/*.cpp)
add_library(kiln_bake STATIC ${KILN_BAKE_SOURCES})
target_link_libraries(kiln_bake PUBLIC kiln_core kiln_ops kiln_packer kiln_pack kiln_gltf kiln_image)
