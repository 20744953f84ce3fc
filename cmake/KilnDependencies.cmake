# Finds every dependency kiln uses, all from Debian 12 packages. A missing one
# stops the configure step with the name of the Debian package to install
# (the full list is in packages.txt, the tests' in packages-test.txt).

macro(kiln_require found pkg what)
  if(NOT ${found})
    message(FATAL_ERROR
      "kiln: ${what} not found. Install the Debian package: apt-get install ${pkg}\n"
      "(or run tools/install-deps, which installs everything in packages.txt and packages-test.txt)")
  endif()
endmacro()

find_package(TBB CONFIG QUIET)
kiln_require(TBB_FOUND libtbb-dev "oneTBB")

find_package(zstd CONFIG QUIET)
kiln_require(zstd_FOUND libzstd-dev "zstd")

find_package(meshoptimizer CONFIG QUIET)
kiln_require(meshoptimizer_FOUND libmeshoptimizer-dev "meshoptimizer")

find_package(draco CONFIG QUIET)
kiln_require(draco_FOUND libdraco-dev "Draco")

find_package(TinyGLTF CONFIG QUIET)
kiln_require(TinyGLTF_FOUND libtinygltf-dev "tinygltf")

find_package(nlohmann_json 3.10 CONFIG QUIET)
kiln_require(nlohmann_json_FOUND nlohmann-json3-dev "nlohmann-json")

find_package(CLI11 CONFIG QUIET)
kiln_require(CLI11_FOUND libcli11-dev "CLI11")

find_package(fmt CONFIG QUIET)
kiln_require(fmt_FOUND libfmt-dev "fmt")

find_package(glm CONFIG QUIET)
kiln_require(glm_FOUND libglm-dev "GLM")

find_package(Imath CONFIG QUIET)
kiln_require(Imath_FOUND libimath-dev "Imath")

find_package(OpenImageIO CONFIG QUIET)
kiln_require(OpenImageIO_FOUND libopenimageio-dev "OpenImageIO")
# Debian's OpenImageIO target names /usr/include/opencv4, which only exists
# when OpenCV is installed; CMake refuses targets with missing include dirs.
set_target_properties(OpenImageIO::OpenImageIO PROPERTIES
  INTERFACE_INCLUDE_DIRECTORIES "/usr/include")
if(TARGET OpenImageIO::OpenImageIO_Util)
  set_target_properties(OpenImageIO::OpenImageIO_Util PROPERTIES
    INTERFACE_INCLUDE_DIRECTORIES "/usr/include")
endif()

find_package(embree 3 CONFIG QUIET)
kiln_require(embree_FOUND libembree-dev "Embree 3")

# cpp-httplib (`kiln view`) ships only a pkg-config file. Its flags matter:
# Debian built the library with TLS and compression on, and the header must
# declare the same classes.
find_package(PkgConfig QUIET)
if(PKG_CONFIG_FOUND)
  pkg_check_modules(CPPHTTPLIB QUIET IMPORTED_TARGET cpp-httplib)
endif()
kiln_require(CPPHTTPLIB_FOUND libcpp-httplib-dev "cpp-httplib")

# PNG encoding (formats/image/png.cpp): deflate and CRC-32.
if(PKG_CONFIG_FOUND)
  pkg_check_modules(LIBDEFLATE QUIET IMPORTED_TARGET libdeflate)
endif()
kiln_require(LIBDEFLATE_FOUND libdeflate-dev "libdeflate")

# `kiln serve`: job records in SQLite, project uploads as tar archives.
if(PKG_CONFIG_FOUND)
  pkg_check_modules(SQLITE3 QUIET IMPORTED_TARGET sqlite3)
  pkg_check_modules(LIBARCHIVE QUIET IMPORTED_TARGET libarchive)
endif()
kiln_require(SQLITE3_FOUND libsqlite3-dev "SQLite 3")
kiln_require(LIBARCHIVE_FOUND libarchive-dev "libarchive")

# SHA-256 of the remote cache protocol.
find_package(OpenSSL QUIET)
kiln_require(OPENSSL_FOUND libssl-dev "OpenSSL")

# OpenSubdiv's CMake config names static libraries Debian does not ship.
find_path(OPENSUBDIV_INCLUDE_DIR opensubdiv/far/topologyRefiner.h)
find_library(OPENSUBDIV_CPU_LIBRARY osdCPU)
if(OPENSUBDIV_INCLUDE_DIR AND OPENSUBDIV_CPU_LIBRARY)
  set(OpenSubdiv_OK TRUE)
  add_library(kiln_opensubdiv INTERFACE)
  target_include_directories(kiln_opensubdiv INTERFACE ${OPENSUBDIV_INCLUDE_DIR})
  target_link_libraries(kiln_opensubdiv INTERFACE ${OPENSUBDIV_CPU_LIBRARY})
endif()
kiln_require(OpenSubdiv_OK libosd-dev "OpenSubdiv")

# xxHash ships no CMake config; its header is all we need (XXH_INLINE_ALL).
find_path(XXHASH_INCLUDE_DIR xxhash.h)
if(XXHASH_INCLUDE_DIR AND EXISTS "${XXHASH_INCLUDE_DIR}/xxh3.h")
  set(xxHash_OK TRUE)
endif()
kiln_require(xxHash_OK libxxhash-dev "xxHash")

if(KILN_BUILD_TESTS)
  find_package(GTest CONFIG QUIET)
  kiln_require(GTest_FOUND "libgtest-dev libgmock-dev" "GoogleTest")
  find_package(benchmark CONFIG QUIET)
  kiln_require(benchmark_FOUND libbenchmark-dev "Google Benchmark")
  # Benchmarks only: the baseline the mesh core is measured against. Its
  # config defines the imported target OpenMeshCore (headers + library).
  find_package(OpenMesh CONFIG QUIET)
  if(OpenMesh_FOUND AND TARGET OpenMeshCore)
    set(OpenMesh_OK TRUE)
  endif()
  kiln_require(OpenMesh_OK libopenmesh-dev "OpenMesh")
endif()
