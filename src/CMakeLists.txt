# One static library per module folder; a module links only the modules named here, so the
# arrows below are the whole dependency graph (they point one way: no cycles).
#
#   util ─┬─> audio ─┬─> model ──> infer          (the inference library users link)
#         └─> motion ┘     │
#   util ──> nn ───────────┴──> train <── data     (training engine; data: GENEA, synth)
#   motion ──> eval     motion, audio ──> render    everything ──> cli
#   nn, model, eval ──> fgd                         (the FGD feature extractor: trains on nn)
#   motion ──> retarget                             (humanoid bones, other skeletons, VMC out)
#   infer, retarget ──> server                       (HTTP + WebSocket, Boost.Beast: `serve`)
#
# Headers: include/transgesture/ is the public API (installed); src/<module>/*.hpp are
# internal, included as "<module>/<name>.hpp".

# tg_module(NAME [PUBLIC deps...] [PRIVATE deps...]): every .cpp of src/NAME/ as tg_NAME.
function(tg_module name)
  cmake_parse_arguments(M "" "" "PUBLIC;PRIVATE" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  add_library(tg_${name} STATIC ${sources} ${M_UNPARSED_ARGUMENTS})
  add_library(transgesture::${name} ALIAS tg_${name})
  # PIC so that the Python extension (a shared object) can link the same libraries;
  # -fno-semantic-interposition keeps GCC inlining as in non-PIC code.
  set_target_properties(tg_${name} PROPERTIES OUTPUT_NAME transgesture_${name}
                        EXPORT_NAME ${name} POSITION_INDEPENDENT_CODE ON)
  target_compile_options(tg_${name} PRIVATE $<$<CXX_COMPILER_ID:GNU>:-fno-semantic-interposition>)
  target_include_directories(tg_${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
    $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(tg_${name} PUBLIC ${M_PUBLIC} PRIVATE ${M_PRIVATE})
endfunction()

# Header-only libraries that no public header includes: build tree only, never exported.
set(EIGEN $<BUILD_INTERFACE:Eigen3::Eigen>)
set(JSON $<BUILD_INTERFACE:nlohmann_json::nlohmann_json>)

configure_file(${PROJECT_SOURCE_DIR}/cmake/version.hpp.in
               ${PROJECT_BINARY_DIR}/include/transgesture/version.hpp @ONLY)

# The GENEA 2022 skeleton is compiled in from its BVH file (motion/genea2022.bvh).
set(GENEA_BVH ${CMAKE_CURRENT_SOURCE_DIR}/motion/genea2022.bvh)
set(GENEA_CPP ${CMAKE_CURRENT_BINARY_DIR}/genea_skeleton.cpp)
add_custom_command(OUTPUT ${GENEA_CPP}
  COMMAND ${CMAKE_COMMAND} -DIN=${GENEA_BVH} -DOUT=${GENEA_CPP}
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
  DEPENDS ${GENEA_BVH} ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
  COMMENT "Embedding the GENEA 2022 skeleton")

tg_module(util PUBLIC Threads::Threads)
tg_module(audio PUBLIC tg_util PRIVATE PkgConfig::SNDFILE PkgConfig::SOXR ${EIGEN} ${JSON})
tg_module(motion ${GENEA_CPP} PUBLIC tg_util ${EIGEN} ${JSON})
tg_module(model PUBLIC tg_audio tg_motion ${JSON})
tg_module(infer PUBLIC tg_model PRIVATE ${EIGEN} hwy::hwy)
tg_module(nn PUBLIC tg_util PkgConfig::OPENBLAS ${EIGEN} PRIVATE hwy::hwy)
tg_module(data PUBLIC tg_audio tg_motion ${JSON})
if(TG_HAVE_FLITE)
  # flite's voices before its language libraries before libflite (static link order).
  list(REVERSE FLITE_LIBRARIES)
  target_link_libraries(tg_data PRIVATE ${FLITE_LIBRARIES} m)
  target_include_directories(tg_data PRIVATE ${FLITE_INCLUDE_DIR})
  target_compile_definitions(tg_data PRIVATE TG_HAVE_FLITE)
endif()
if(ESPEAK_FOUND)
  target_link_libraries(tg_data PRIVATE PkgConfig::ESPEAK)
  target_compile_definitions(tg_data PRIVATE TG_HAVE_ESPEAK)
endif()
tg_module(train PUBLIC tg_nn tg_model tg_data ${JSON})
tg_module(eval PUBLIC tg_motion ${JSON})
tg_module(render PUBLIC tg_motion tg_audio ${EIGEN})
tg_module(fgd PUBLIC tg_nn tg_model tg_eval ${JSON})
tg_module(retarget PUBLIC tg_motion PRIVATE ${JSON} PkgConfig::LO)
tg_module(server PUBLIC tg_infer tg_retarget PRIVATE Boost::headers ${EIGEN} ${JSON})
# Without --viewer, a binary in this build tree serves the source tree's viewer/.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/server/server.cpp PROPERTIES COMPILE_DEFINITIONS
  "TG_BUILD_DIR=\"${PROJECT_BINARY_DIR}\";TG_SOURCE_VIEWER=\"${PROJECT_SOURCE_DIR}/viewer\"")
# Eigen's products go to OpenBLAS only in the training engine; inference needs no BLAS.
target_compile_definitions(tg_nn PUBLIC $<BUILD_INTERFACE:EIGEN_USE_BLAS>)
foreach(m util audio motion model infer nn data train eval render fgd retarget server)
  target_compile_definitions(tg_${m} PRIVATE EIGEN_DONT_PARALLELIZE)
endforeach()

# The CLI: each subcommand registers itself from its own file in cli/.
file(GLOB TG_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(transgesture_cli ${TG_CLI_SOURCES})
set_target_properties(transgesture_cli PROPERTIES OUTPUT_NAME transgesture
                      RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(transgesture_cli PRIVATE tg_infer tg_train tg_data tg_eval tg_render tg_fgd tg_retarget tg_server CLI11::CLI11)
target_compile_definitions(transgesture_cli PRIVATE TG_NATIVE_BUILD=$<BOOL:${TG_NATIVE}>)
