find_package(benchmark REQUIRED)

# Google Benchmark micro-benchmarks: bench/bench_<concept>.cpp -> bench_<concept>.
file(GLOB TG_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${TG_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE transgesture benchmark::benchmark benchmark::benchmark_main)
endforeach()

# transgesture-bench: end-to-end figures (train, stream) with --json output.
file(GLOB TG_TOOL_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tools/bench/*.cpp)
if(TG_TOOL_BENCH_SOURCES)
  add_executable(transgesture_bench ${TG_TOOL_BENCH_SOURCES})
  set_target_properties(transgesture_bench PROPERTIES OUTPUT_NAME transgesture-bench)
  target_link_libraries(transgesture_bench PRIVATE transgesture CLI11::CLI11)
endif()
