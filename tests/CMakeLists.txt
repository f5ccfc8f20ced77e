find_package(GTest REQUIRED)
include(GoogleTest)

# Tests mirror the modules: tests/<module>/test_<concept>.cpp -> test_<concept>, linked with
# that module's library (and the extra modules named here, for oracles and fixtures).
set(TG_TEST_LINK_util tg_util)
set(TG_TEST_LINK_audio tg_audio)
set(TG_TEST_LINK_motion tg_motion)
set(TG_TEST_LINK_model tg_model)
set(TG_TEST_LINK_nn tg_nn hwy::hwy)          # hwy: every SIMD target in turn
set(TG_TEST_LINK_train tg_train tg_infer)
set(TG_TEST_LINK_data tg_data tg_model)  # model files of the end-to-end runs
set(TG_TEST_LINK_eval tg_eval tg_data)        # synthetic takes as fixtures
set(TG_TEST_LINK_render tg_render tg_data)
set(TG_TEST_LINK_infer tg_infer tg_train hwy::hwy)   # the training network's step() is the oracle
set(TG_TEST_LINK_cli tg_infer tg_train tg_eval tg_fgd)
set(TG_TEST_LINK_fgd tg_fgd tg_data)        # synthetic takes as training data
set(TG_TEST_LINK_retarget tg_retarget tg_infer PkgConfig::LO)  # generated motion; a VMC receiver
set(TG_TEST_LINK_server tg_server Boost::headers PkgConfig::LO)  # Beast clients against the real binary; VMC

# Cross builds: the tests start the CLI through the emulator as well (a shell wrapper, so no
# binfmt_misc registration is needed on the build machine).
if(CMAKE_CROSSCOMPILING_EMULATOR)
  list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " tg_emulator)
  set(TG_CLI_RUN ${PROJECT_BINARY_DIR}/transgesture-emulated)
  file(GENERATE OUTPUT ${TG_CLI_RUN}
       CONTENT "#!/bin/sh\nexec ${tg_emulator} '$<TARGET_FILE:transgesture_cli>' \"$@\"\n"
       FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
else()
  set(TG_CLI_RUN $<TARGET_FILE:transgesture_cli>)
endif()

foreach(module util audio motion model nn train data eval render infer fgd cli retarget server)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/test_*.cpp)
  foreach(src ${sources})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})  # support/
    target_link_libraries(${name} PRIVATE ${TG_TEST_LINK_${module}} GTest::gtest GTest::gtest_main)
    target_compile_definitions(${name} PRIVATE
      TG_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/fixtures"
      TG_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
      TG_CLI_PATH="${TG_CLI_RUN}")
    add_dependencies(${name} transgesture_cli)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 LABELS ${module})
  endforeach()
endforeach()

# Beyond the modules: the installed package as an outside project uses it (label install),
# and the documentation's C++ snippets (label docs). Shell scripts; see their top comments.
find_program(TG_BASH bash REQUIRED)
add_executable(tg_make_model install/make_model.cpp)  # an untrained model file for the test
target_link_libraries(tg_make_model PRIVATE tg_model)
add_executable(tg_npy_diff tools/npy_diff.cpp)  # largest difference of two arrays (test-arm64)
target_link_libraries(tg_npy_diff PRIVATE tg_util)
set(TG_INSTALL_WAV ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/mfcc/speech_16k.wav)  # real speech
add_test(NAME install
  COMMAND ${TG_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/install/test_install.sh ${PROJECT_BINARY_DIR}
          ${PROJECT_SOURCE_DIR} ${CMAKE_INSTALL_LIBDIR} $<TARGET_FILE:tg_make_model> ${TG_INSTALL_WAV})
set_tests_properties(install PROPERTIES LABELS install TIMEOUT 600)
add_test(NAME doc_snippets
  COMMAND ${TG_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/docs/test_snippets.sh ${PROJECT_SOURCE_DIR}
          ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/install/shadow)
set_tests_properties(doc_snippets PROPERTIES LABELS docs TIMEOUT 300)

# The browser viewer (viewer/) in headless Chromium against a real `serve` (label browser).
add_subdirectory(browser)

# Retargeted BVH in Blender and three.js (label retarget).
add_subdirectory(retarget)
