# File formats. Nothing here knows about the graph or the operators.

add_library(kiln_io STATIC io/atomic_file.cpp io/read_file.cpp io/read_scope.cpp)
target_include_directories(kiln_io PUBLIC ${PROJECT_SOURCE_DIR})

file(GLOB KILN_PROJECT_FORMAT_SOURCES CONFIGURE_DEPENDS project/*.cpp)
add_library(kiln_project_format STATIC ${KILN_PROJECT_FORMAT_SOURCES})
target_link_libraries(kiln_project_format PUBLIC kiln_io nlohmann_json::nlohmann_json fmt::fmt)

# The pack reader is kept dependency-light (zstd, xxHash, meshoptimizer) so runtimes can embed it;
# Draco is needed only by the Draco GeoBuffer codec (pack/draco_codec.{h,cpp}).
file(GLOB KILN_PACK_SOURCES CONFIGURE_DEPENDS pack/*.cpp)
add_library(kiln_pack STATIC ${KILN_PACK_SOURCES})
target_include_directories(kiln_pack PUBLIC ${PROJECT_SOURCE_DIR} ${XXHASH_INCLUDE_DIR})
target_link_libraries(kiln_pack PUBLIC kiln_io zstd::libzstd_shared meshoptimizer::meshoptimizer)
# (libtinygltf comes first in every link: see the top-level CMakeLists.txt.)
target_link_libraries(kiln_pack PRIVATE draco::draco)
# The writer encodes chunks in parallel; the reader does not use TBB.
target_link_libraries(kiln_pack PRIVATE TBB::tbb)

file(GLOB KILN_IMAGE_SOURCES CONFIGURE_DEPENDS image/*.cpp)
add_library(kiln_image STATIC ${KILN_IMAGE_SOURCES})
# Not OpenImageIO: see formats/image/png.h.
target_link_libraries(kiln_image PUBLIC kiln_io PRIVATE PkgConfig::LIBDEFLATE)

file(GLOB KILN_GLTF_SOURCES CONFIGURE_DEPENDS gltf/*.cpp)
add_library(kiln_gltf STATIC ${KILN_GLTF_SOURCES})
target_link_libraries(kiln_gltf PUBLIC kiln_io glm::glm TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json)
# Draco for the writer's KHR_draco_mesh_compression (gltf/gltf_writer.cpp).
target_link_libraries(kiln_gltf PRIVATE draco::draco)

# OBJ import: a small strict reader of our own (see obj/obj_reader.h).
file(GLOB KILN_OBJ_SOURCES CONFIGURE_DEPENDS obj/*.cpp)
add_library(kiln_obj STATIC ${KILN_OBJ_SOURCES})
target_include_directories(kiln_obj PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kiln_obj PUBLIC kiln_io glm::glm)
