file(GLOB KILN_CLI_SOURCES CONFIGURE_DEPENDS *.cpp)
add_executable(kiln ${KILN_CLI_SOURCES})
target_link_libraries(kiln PRIVATE kiln_serve kiln_engine CLI11::CLI11 PkgConfig::CPPHTTPLIB)
# `kiln view` serves its page and three.js from the source tree unless told
# otherwise (--viewer-dir).
target_compile_definitions(kiln PRIVATE KILN_VERSION="${PROJECT_VERSION}"
  KILN_VIEWER_DIR="${CMAKE_CURRENT_SOURCE_DIR}/viewer")
# The binary sits at the top of the build tree: build/kiln.
set_target_properties(kiln PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
install(TARGETS kiln RUNTIME DESTINATION bin)
# The OpenImageIO module kiln loads on first use (baker/CMakeLists.txt) is
# built whenever kiln is.
add_dependencies(kiln kiln_oiio)
