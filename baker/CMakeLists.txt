# The core: value types, generators, registry and graph engine.
file(GLOB KILN_CORE_SOURCES CONFIGURE_DEPENDS
  graph/*.cpp cache/*.cpp texture/*.cpp mesh/*.cpp material/*.cpp ops/registry.cpp
  ops/op_context.cpp)
add_library(kiln_core STATIC ${KILN_CORE_SOURCES})
target_include_directories(kiln_core PUBLIC ${PROJECT_SOURCE_DIR} ${XXHASH_INCLUDE_DIR})
target_link_libraries(kiln_core PUBLIC kiln_project_format kiln_opensubdiv glm::glm TBB::tbb fmt::fmt
  nlohmann_json::nlohmann_json embree)
# Not OpenImageIO: what needs it is loaded on first use with dlopen (below).
target_link_libraries(kiln_core PRIVATE ${CMAKE_DL_LIBS})
# The value codec (cache/value_codec.cpp) compresses cached op results.
target_link_libraries(kiln_core PRIVATE zstd::libzstd_shared)
# The remote cache (cache/remote_cache.cpp) speaks HTTP and hashes with
# SHA-256; tests serve it from in-process cpp-httplib servers.
target_link_libraries(kiln_core PUBLIC PkgConfig::CPPHTTPLIB PRIVATE OpenSSL::Crypto)

# kiln's uses of OpenImageIO (image import, resize, text), kept out of the
# kiln binary: OIIO and the ~260 libraries it pulls in cost ~0.2 s at every
# start. They are the module libkiln_oiio.so beside build/kiln, which kiln
# dlopen()s the first time an op needs it (baker/texture/oiio_module.h).
# Tests link the same objects directly instead (kiln_oiio_linked).
add_library(kiln_oiio_objects OBJECT oiio/import.cpp oiio/resize.cpp oiio/text.cpp oiio/module.cpp)
set_target_properties(kiln_oiio_objects PROPERTIES POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(kiln_oiio_objects PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(kiln_oiio_objects PUBLIC OpenImageIO::OpenImageIO glm::glm)
add_library(kiln_oiio MODULE $<TARGET_OBJECTS:kiln_oiio_objects>)
target_link_libraries(kiln_oiio PRIVATE OpenImageIO::OpenImageIO)
# Every symbol it uses must come from its own libraries: it cannot count on
# kiln's. Not checked in sanitizer builds, where the sanitizers' runtime
# comes with the executable that loads the module.
if(NOT (KILN_SANITIZE OR KILN_BUILD_FUZZ))
  target_link_options(kiln_oiio PRIVATE "LINKER:-z,defs")
endif()
set_target_properties(kiln_oiio PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
install(TARGETS kiln_oiio LIBRARY DESTINATION lib/kiln)
add_library(kiln_oiio_linked INTERFACE)
target_sources(kiln_oiio_linked INTERFACE $<TARGET_OBJECTS:kiln_oiio_objects>)
target_link_libraries(kiln_oiio_linked INTERFACE OpenImageIO::OpenImageIO)

# Operators register themselves at static-initialisation time, so nothing
# references their object files: in a static library the linker would drop
# them. They are an OBJECT library whose objects kiln_engine adds to every
# executable directly.
file(GLOB KILN_OP_SOURCES CONFIGURE_DEPENDS ops/texture_*.cpp ops/mesh_*.cpp ops/material*.cpp
  ops/bake_*.cpp)
add_library(kiln_ops OBJECT ${KILN_OP_SOURCES})
target_link_libraries(kiln_ops PUBLIC kiln_core kiln_image)
# mesh.import reads glTF and OBJ files.
target_link_libraries(kiln_ops PUBLIC kiln_gltf kiln_obj)

# The bake pipeline: project -> graph -> ops -> packer -> writers.
file(GLOB KILN_BAKE_SOURCES CONFIGURE_DEPENDS bake/*.cpp)
add_library(kiln_bake STATIC ${KILN_BAKE_SOURCES})
# Cached outputs are keyed by the version: another kiln may write other bytes.
target_compile_definitions(kiln_bake PRIVATE KILN_VERSION="${PROJECT_VERSION}")
target_link_libraries(kiln_bake PUBLIC kiln_core kiln_packer kiln_pack kiln_gltf kiln_image)

# What executables link: the pipeline plus every operator.
add_library(kiln_engine INTERFACE)
target_sources(kiln_engine INTERFACE $<TARGET_OBJECTS:kiln_ops>)
target_link_libraries(kiln_engine INTERFACE kiln_bake kiln_ops)
