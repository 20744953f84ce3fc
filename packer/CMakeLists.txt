file(GLOB KILN_PACKER_SOURCES CONFIGURE_DEPENDS *.cpp)
add_library(kiln_packer STATIC ${KILN_PACKER_SOURCES})
target_link_libraries(kiln_packer PUBLIC kiln_core kiln_pack meshoptimizer::meshoptimizer)
