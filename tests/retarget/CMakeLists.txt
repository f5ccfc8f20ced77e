# Outside oracles of retargeted BVH (label retarget): Blender's BVH importer and three.js's
# BVHLoader must reproduce our forward kinematics (test_viewers.sh). Nothing is skipped: a
# missing blender, node or viewer/node_modules fails them with a message.
add_executable(tg_fk_reference fk_reference.cpp)
target_include_directories(tg_fk_reference PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(tg_fk_reference PRIVATE tg_retarget nlohmann_json::nlohmann_json)
foreach(mode blender three)
  add_test(NAME retarget_${mode}
    COMMAND ${TG_BASH} ${CMAKE_CURRENT_SOURCE_DIR}/test_viewers.sh ${mode} $<TARGET_FILE:transgesture_cli>
            $<TARGET_FILE:tg_fk_reference> ${PROJECT_SOURCE_DIR}/tests/fixtures/mixamo_zyx.bvh ${PROJECT_SOURCE_DIR})
  set_tests_properties(retarget_${mode} PROPERTIES LABELS retarget TIMEOUT 120)
endforeach()
