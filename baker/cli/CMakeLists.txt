file(GLOB KILN_CLI_SOURCES CONFIGURE_DEPENDS *.cpp)
add_executable(kiln ${KILN_CLI_SOURCES})
target_link_libraries(kiln PRIVATE kiln_engine CLI11::CLI11)
target_compile_definitions(kiln PRIVATE KILN_VERSION="${PROJECT_VERSION}")
# The binary sits at the top of the build tree: build/kiln.
set_target_properties(kiln PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
install(TARGETS kiln RUNTIME DESTINATION bin)
