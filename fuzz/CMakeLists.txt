# libFuzzer harnesses: fuzz/fuzz_<target>.cpp, built with clang -fsanitize=fuzzer,address
# (the top-level CMakeLists instruments every module when TG_BUILD_FUZZ is on).
file(GLOB TG_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(src ${TG_FUZZ_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address)
  target_link_libraries(${name} PRIVATE tg_infer)
endforeach()
target_link_libraries(fuzz_ws_frame PRIVATE tg_server)
