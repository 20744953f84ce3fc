# `kiln serve`: a bake queue over HTTP (docs/serve.md). Uploads, job records,
# the queue and the HTTP API, over the same bake pipeline as `kiln bake`.
file(GLOB KILN_SERVE_SOURCES CONFIGURE_DEPENDS *.cpp)
add_library(kiln_serve STATIC ${KILN_SERVE_SOURCES})
target_link_libraries(kiln_serve PUBLIC kiln_bake PkgConfig::CPPHTTPLIB
  PRIVATE PkgConfig::SQLITE3 PkgConfig::LIBARCHIVE)
