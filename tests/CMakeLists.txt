# Tests: plain C programs and shell scripts registered with ctest.
# Labels: quick (seconds), slow (meshes the full seed case).

function(fdem_test name)
  cmake_parse_arguments(T "" "LABEL;TIMEOUT" "SOURCES" ${ARGN})
  add_executable(${name} ${name}.c ${T_SOURCES})
  target_link_libraries(${name} PRIVATE fdem)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/core/src ${GMSH_INCLUDE_DIR})
  target_compile_definitions(${name} PRIVATE FDEM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(${name} PROPERTIES LABELS "${T_LABEL}")
  if(T_TIMEOUT)
    set_tests_properties(${name} PROPERTIES TIMEOUT ${T_TIMEOUT})
  endif()
endfunction()

fdem_test(test_scene_validation LABEL quick)
fdem_test(test_mesh_import LABEL quick)
fdem_test(test_topology LABEL quick)
