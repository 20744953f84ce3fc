# `kiln serve`: a bake queue over HTTP (docs/serve.md). Uploads, job records,
# the queue and the HTTP API, over the same bake pipeline as `kiln bake`.
file(GLOB KILN_SERVE_SOURCES CONFIGURE_DEPENDS *.cpp)
add_library(kiln_serve STATIC ${KILN_SERVE_SOURCES})
target_link_libraries(kiln_serve PUBLIC kiln_bake PkgConfig::CPPHTTPLIB
  PRIVATE PkgConfig::SQLITE3 PkgConfig::LIBARCHIVE)
target_compile_definitions(kiln_serve PRIVATE KILN_VERSION="${PROJECT_VERSION}")

# The OpenAPI description is committed as openapi.json and compiled in, so
# that every kiln serves the description of its own API.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/openapi.json)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/openapi.json KILN_OPENAPI_JSON)
configure_file(openapi_document.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/openapi_document.cpp @ONLY)
target_sources(kiln_serve PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/openapi_document.cpp)
