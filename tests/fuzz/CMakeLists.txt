# libFuzzer targets (clang only): ./build.sh fuzz
add_executable(fuzz_project fuzz_project.cpp)
target_link_libraries(fuzz_project PRIVATE kiln_core kiln_ops)
target_link_options(fuzz_project PRIVATE -fsanitize=fuzzer)

add_executable(fuzz_pack fuzz_pack.cpp)
target_link_libraries(fuzz_pack PRIVATE kiln_pack)
target_link_options(fuzz_pack PRIVATE -fsanitize=fuzzer)

add_executable(fuzz_gltf fuzz_gltf.cpp)
target_link_libraries(fuzz_gltf PRIVATE kiln_gltf)
target_link_options(fuzz_gltf PRIVATE -fsanitize=fuzzer)

add_executable(fuzz_obj fuzz_obj.cpp)
target_link_libraries(fuzz_obj PRIVATE kiln_obj)
target_link_options(fuzz_obj PRIVATE -fsanitize=fuzzer)

add_executable(fuzz_tar fuzz_tar.cpp)
target_link_libraries(fuzz_tar PRIVATE kiln_serve)
target_link_options(fuzz_tar PRIVATE -fsanitize=fuzzer)
