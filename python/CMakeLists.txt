# The Python package `transgesture`: the pybind11 extension _transgesture plus the pure
# Python files of transgesture/. In the build tree it is importable as
#   PYTHONPATH=build/python /usr/bin/python3 -c 'import transgesture'
# and `cmake --install` puts it in TG_PYTHON_INSTALL_DIR (relative to the prefix).

pybind11_add_module(_transgesture MODULE
  src/module.cpp src/bind_generator.cpp src/bind_motion.cpp src/bind_metrics.cpp)
target_link_libraries(_transgesture PRIVATE tg_infer tg_eval)
set(TG_PY_PKG ${CMAKE_CURRENT_BINARY_DIR}/transgesture)
set_target_properties(_transgesture PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${TG_PY_PKG})

set(TG_PY_FILES __init__.py __init__.pyi py.typed)
foreach(f ${TG_PY_FILES})
  configure_file(transgesture/${f} ${TG_PY_PKG}/${f} COPYONLY)
endforeach()

# Where /usr/bin/python3 looks, relative to the prefix: lib/python3.X/dist-packages on
# Debian (its sysconfig scheme is rooted at /usr/local), lib/python3.X/site-packages elsewhere.
execute_process(COMMAND ${Python3_EXECUTABLE} -c
  "import os, sysconfig; print(os.path.relpath(sysconfig.get_path('platlib'), sysconfig.get_path('data')))"
  OUTPUT_VARIABLE TG_PY_SITE_REL OUTPUT_STRIP_TRAILING_WHITESPACE)
set(TG_PYTHON_INSTALL_DIR ${TG_PY_SITE_REL} CACHE STRING
    "Install directory of the Python package, relative to CMAKE_INSTALL_PREFIX")
install(TARGETS _transgesture LIBRARY DESTINATION ${TG_PYTHON_INSTALL_DIR}/transgesture)
foreach(f ${TG_PY_FILES})
  install(FILES transgesture/${f} DESTINATION ${TG_PYTHON_INSTALL_DIR}/transgesture)
endforeach()

if(TG_BUILD_TESTS)
  # pytest (python3-pytest) from the same interpreter; a missing pytest or an import failure
  # fails the test. One CTest test per file; the thread test runs alone (it times 2 cores).
  file(GLOB TG_PY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(t ${TG_PY_TESTS})
    get_filename_component(name ${t} NAME_WE)
    add_test(NAME python_${name}
      COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t})
    set_tests_properties(python_${name} PROPERTIES LABELS python TIMEOUT 600
      ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};TG_BUILD_DIR=${PROJECT_BINARY_DIR};TG_PY_INSTALL_DIR=${TG_PYTHON_INSTALL_DIR};TG_PY_BUILD=${TG_PY_PKG};TG_CLI=$<TARGET_FILE:transgesture_cli>;TG_MAKE_MODEL=$<TARGET_FILE:tg_make_model>;TG_WAV=${PROJECT_SOURCE_DIR}/tests/fixtures/mfcc/speech_16k.wav;TG_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  endforeach()
  set_tests_properties(python_test_threads PROPERTIES RUN_SERIAL TRUE)
endif()
