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
