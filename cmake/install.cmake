# `cmake --install build --prefix P`: the public headers, the inference libraries (util, audio,
# motion, model, infer: what transgesture::infer links, nothing of training), the CLI, a CMake
# package (find_package(transgesture) -> transgesture::infer) and transgesture.pc.
include(CMakePackageConfigHelpers)

set(TG_INSTALL_LIBS tg_util tg_audio tg_motion tg_model tg_infer)
set(TG_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/transgesture)

# std::span in transgesture.hpp: consumers must compile as C++20 too.
target_compile_features(tg_util PUBLIC cxx_std_20)

install(TARGETS ${TG_INSTALL_LIBS} EXPORT transgestureTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS transgesture_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# include/transgesture/ holds only public headers; src/ is internal and never installed.
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/transgesture
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp")
install(FILES ${PROJECT_BINARY_DIR}/include/transgesture/version.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/transgesture)

install(EXPORT transgestureTargets NAMESPACE transgesture::
        FILE transgestureTargets.cmake DESTINATION ${TG_INSTALL_CMAKEDIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/transgestureConfig.cmake.in
  ${PROJECT_BINARY_DIR}/cmake/transgestureConfig.cmake
  INSTALL_DESTINATION ${TG_INSTALL_CMAKEDIR})
# 0.x: a minor release may break the API.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cmake/transgestureConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/cmake/transgestureConfig.cmake
              ${PROJECT_BINARY_DIR}/cmake/transgestureConfigVersion.cmake
        DESTINATION ${TG_INSTALL_CMAKEDIR})

# The .pc file finds its prefix from its own location, so `--prefix P` at install time works.
file(RELATIVE_PATH TG_PC_PREFIX_REL /p/${CMAKE_INSTALL_LIBDIR}/pkgconfig /p)
string(REGEX REPLACE "/$" "" TG_PC_PREFIX_REL "${TG_PC_PREFIX_REL}")  # "../../" -> "../.."
configure_file(${PROJECT_SOURCE_DIR}/cmake/transgesture.pc.in
               ${PROJECT_BINARY_DIR}/cmake/transgesture.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/cmake/transgesture.pc
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# The browser viewer of an installed `serve`, in share/transgesture/viewer (where serve looks,
# beside its bin/): the page's own files and the two files of three.js (npm ci) it imports.
option(TG_INSTALL_VIEWER "install the browser viewer (needs npm ci in viewer/)" ON)
if(TG_INSTALL_VIEWER)
  set(TG_VIEWER_SRC ${PROJECT_SOURCE_DIR}/viewer)
  set(TG_VIEWER_DEST ${CMAKE_INSTALL_DATADIR}/transgesture/viewer)
  file(GLOB TG_VIEWER_FILES ${TG_VIEWER_SRC}/*.js ${TG_VIEWER_SRC}/*.html ${TG_VIEWER_SRC}/*.css)
  install(FILES ${TG_VIEWER_FILES} DESTINATION ${TG_VIEWER_DEST})
  set(TG_THREE ${TG_VIEWER_SRC}/node_modules/three)
  # A viewer without three.js would install quietly and show a blank page: refuse instead.
  install(CODE "if(NOT EXISTS \"${TG_THREE}/build/three.module.js\")
    message(FATAL_ERROR \"${TG_THREE} is missing: run 'npm ci' in viewer/ (scripts/setup does), or configure with -DTG_INSTALL_VIEWER=OFF\")
  endif()")
  install(FILES ${TG_THREE}/LICENSE ${TG_THREE}/package.json DESTINATION ${TG_VIEWER_DEST}/node_modules/three OPTIONAL)
  install(FILES ${TG_THREE}/build/three.module.js ${TG_THREE}/build/three.core.js
          DESTINATION ${TG_VIEWER_DEST}/node_modules/three/build OPTIONAL)
  install(FILES ${TG_THREE}/examples/jsm/controls/OrbitControls.js
          DESTINATION ${TG_VIEWER_DEST}/node_modules/three/examples/jsm/controls OPTIONAL)
endif()
