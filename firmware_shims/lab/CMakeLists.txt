add_executable(tars-lab tars_lab.c)
target_link_libraries(tars-lab PRIVATE tars_base)
# tars-lab starts these, so building it builds them. Deferred to the end of
# configuration: tars-server is defined in a directory added after this one.
function(tars_lab_dependencies)
  foreach(t tars-server tars-puma-emu tars_v4l2emu tars_lab_scene)
    if(TARGET ${t})
      add_dependencies(tars-lab ${t})
    endif()
  endforeach()
endfunction()
cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL tars_lab_dependencies)
# --video scene films through the ground-truth calibration kept here.
target_compile_definitions(tars-lab PRIVATE TARS_LAB_CALIB_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
