# libFuzzer targets (clang only; cmake --preset fuzz && cmake --build --preset fuzz).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "CUBEPLAN_FUZZ needs clang (libFuzzer): configure with --preset fuzz")
endif()
# The link's decoder, built from its sources alone with the fuzzer and the sanitizers.
add_executable(fuzz_link_frame fuzz_link_frame.cpp ${PROJECT_SOURCE_DIR}/testbed/link_frame.cpp)
target_include_directories(fuzz_link_frame PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_options(fuzz_link_frame PRIVATE -fsanitize=fuzzer,address,undefined
                       -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
target_link_options(fuzz_link_frame PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(fuzz_link_frame PRIVATE OpenSSL::Crypto ZLIB::ZLIB cubeplan_warnings)
