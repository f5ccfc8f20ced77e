find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable per concept: tests/test_<concept>.cpp -> test_<concept>.
file(GLOB TG_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
foreach(src ${TG_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE transgesture GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    TG_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
    TG_CLI_PATH="$<TARGET_FILE:transgesture_cli>")
  add_dependencies(${name} transgesture_cli)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endforeach()
