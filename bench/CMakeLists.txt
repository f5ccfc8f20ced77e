# Every benchmark lives here.
#   bench_<concept>.cpp  Google Benchmark micro-benchmarks (one executable each)
#   tool/                transgesture-bench: end-to-end figures (train, stream), --json
find_package(benchmark REQUIRED)

file(GLOB TG_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${TG_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE tg_infer tg_train benchmark::benchmark benchmark::benchmark_main)
  target_compile_definitions(${name} PRIVATE TG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()

file(GLOB TG_TOOL_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tool/*.cpp)
add_executable(transgesture_bench ${TG_TOOL_BENCH_SOURCES})
set_target_properties(transgesture_bench PROPERTIES OUTPUT_NAME transgesture-bench)
target_link_libraries(transgesture_bench PRIVATE tg_infer tg_train CLI11::CLI11)

# serve/: transgesture-serve-bench, N real-time WebSocket sessions against a running server
# (scripts/bench-serve drives it).
add_executable(transgesture_serve_bench ${CMAKE_CURRENT_SOURCE_DIR}/serve/serve_bench.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/serve/load_client.cpp)
set_target_properties(transgesture_serve_bench PROPERTIES OUTPUT_NAME transgesture-serve-bench)
target_link_libraries(transgesture_serve_bench PRIVATE tg_audio CLI11::CLI11)
