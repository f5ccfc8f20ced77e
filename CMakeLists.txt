cmake_minimum_required(VERSION 3.22)
project(transgesture VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TG_BUILD_TESTS "Build the GoogleTest suite" ON)
option(TG_BUILD_BENCH "Build the Google Benchmark suite" ON)
option(TG_BUILD_FUZZ "Build libFuzzer harnesses (needs clang)" OFF)
option(TG_NATIVE "Optimise for this machine's CPU (-march=native)" ON)

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)
pkg_check_modules(SOXR REQUIRED IMPORTED_TARGET soxr)
pkg_check_modules(OPENBLAS REQUIRED IMPORTED_TARGET openblas)

add_compile_options(-Wall -Wextra)
if(TG_NATIVE)
  add_compile_options(-march=native)
endif()

# One library, one concept per file; new files are picked up on reconfigure.
file(GLOB TG_LIB_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.cpp)
add_library(transgesture STATIC ${TG_LIB_SOURCES})
target_include_directories(transgesture PUBLIC ${CMAKE_SOURCE_DIR}/include)
target_compile_definitions(transgesture PUBLIC EIGEN_USE_BLAS EIGEN_DONT_PARALLELIZE
                           TG_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
target_link_libraries(transgesture PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
                      PkgConfig::OPENBLAS PkgConfig::SNDFILE PkgConfig::SOXR Threads::Threads)

# The CLI: each subcommand registers itself from its own file in src/cli/.
file(GLOB TG_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/cli/*.cpp)
add_executable(transgesture_cli ${TG_CLI_SOURCES})
set_target_properties(transgesture_cli PROPERTIES OUTPUT_NAME transgesture)
target_link_libraries(transgesture_cli PRIVATE transgesture CLI11::CLI11)

if(TG_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TG_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(TG_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
